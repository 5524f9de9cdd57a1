#pragma once
/// \file json_limits.hpp
/// JSON read with the limits a hostile file needs: nlohmann parses iteratively, but its
/// dump(), comparisons and destructors recurse, so a value nested 100 000 deep overflows the
/// stack long after parsing; a duplicate key (also one spelled with an escape, `"a\u0062"` for
/// `"ab"`) silently lets the last value win; ordered_json inserts every key with a linear
/// search, so an object with 10^5 keys takes seconds and one with 10^6 keys minutes to build;
/// and nlohmann stops at a NUL byte as at the end of the text, so `{...}\0garbage` parsed.
/// All four are refused while parsing (the key count before the key reaches the document).

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace vgrade::io {

struct JsonLimits {
  int max_depth = 32;  ///< deepest [ / { nesting accepted
  /// Most keys one object may have (the parse stops at the first one over it).
  std::size_t max_object_keys = std::numeric_limits<std::size_t>::max();
  /// Optional: text appended to a message about the JSON path given, e.g. " (line 3, column
  /// 5)"; empty function = nothing.
  std::function<std::string(const std::string& path)> place;
};

/// Parses `text` as `JsonT` (nlohmann::json or ordered_json). Throws InputError(source, field,
/// ...) for a syntax error (field "line L, column C"), anything but whitespace after the
/// top-level value (a NUL byte included; field "line L, column C"), nesting deeper than
/// `limits.max_depth` ([ and { count), an object with more than `limits.max_object_keys` keys
/// or a key given twice in one object, compared after unescaping (field: the JSON path, e.g.
/// `parts[1].name`).
template <typename JsonT>
JsonT parse_json_limited(std::string_view text, const std::string& source,
                         const JsonLimits& limits);

/// The same with only a depth limit.
template <typename JsonT>
JsonT parse_json_limited(std::string_view text, const std::string& source, int max_depth) {
  JsonLimits limits;
  limits.max_depth = max_depth;
  return parse_json_limited<JsonT>(text, source, limits);
}

/// "line L, column C" of byte `offset` of `text` (both from 1).
std::string json_line_column(std::string_view text, std::size_t offset);

extern template nlohmann::json parse_json_limited<nlohmann::json>(std::string_view,
                                                                  const std::string&,
                                                                  const JsonLimits&);
extern template nlohmann::ordered_json parse_json_limited<nlohmann::ordered_json>(
    std::string_view, const std::string&, const JsonLimits&);

}  // namespace vgrade::io
