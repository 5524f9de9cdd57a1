#pragma once
/// \file json_checks.hpp
/// Internal to io/: the small helpers every JSON reader of io/ shares for its messages (type
/// names, "did you mean", number formatting) and numeric range checks. Includes nlohmann, so
/// only .cpp files include it.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vgrade::io::json_checks {

using Json = nlohmann::ordered_json;

inline std::string format_number(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

inline std::string in_quotes(std::string_view s) {
  std::string quoted;  // not "\"" + std::string(s): GCC 12 warns (-Wrestrict) on that
  quoted.reserve(s.size() + 2);
  quoted += '"';
  quoted += s;
  quoted += '"';
  return quoted;
}

inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// The closest candidate within a small edit distance, or "".
inline std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

inline std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string n = nearest(word, candidates);
  return n.empty() ? std::string() : " (did you mean " + in_quotes(n) + "?)";
}

inline std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string s;
  for (const std::string& i : items) {
    if (!s.empty()) s += sep;
    s += i;
  }
  return s;
}

inline std::string type_phrase(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

/// Numeric range check. Bounds are inclusive unless the *_open flag is set.
struct Range {
  double lo = -1e9;
  double hi = 1e9;
  bool lo_open = false;
  bool hi_open = false;

  static Range positive(double hi = 1e9) { return {0.0, hi, true, false}; }
  static Range non_negative(double hi = 1e9) { return {0.0, hi, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  /// Names the whole interval when it is a natural one ([0, 1], [-360, 360]); for wide
  /// sanity bounds only the side that `v` violates.
  std::string describe(double v) const {
    const std::string low = std::string(lo_open ? "> " : ">= ") + format_number(lo);
    const std::string high = std::string(hi_open ? "< " : "<= ") + format_number(hi);
    if (hi - lo <= 1000)
      return std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
             format_number(hi) + (hi_open ? ")" : "]");
    return "must be " + ((lo_open ? v <= lo : v < lo) ? low : high);
  }
};

}  // namespace vgrade::io::json_checks
