#pragma once
/// \file json_limits.hpp
/// JSON read with the limits a hostile file needs: nlohmann parses iteratively, but its
/// dump(), comparisons and destructors recurse, so a value nested 100 000 deep overflows the
/// stack long after parsing; and a duplicate key (also one spelled with an escape,
/// `"a\u0062"` for `"ab"`) silently lets the last value win. Both are refused while parsing.

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace vgrade::io {

/// Parses `text` as `JsonT` (nlohmann::json or ordered_json). Throws InputError(source, "",
/// ...) for a syntax error, nesting deeper than `max_depth` ([ and { count) or a key given
/// twice in one object (named with its JSON path).
template <typename JsonT>
JsonT parse_json_limited(std::string_view text, const std::string& source, int max_depth);

extern template nlohmann::json parse_json_limited<nlohmann::json>(std::string_view,
                                                                  const std::string&, int);
extern template nlohmann::ordered_json parse_json_limited<nlohmann::ordered_json>(
    std::string_view, const std::string&, int);

}  // namespace vgrade::io
