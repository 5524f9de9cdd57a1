#pragma once
/// \file format.hpp
/// Locale-independent number formatting for output files (std::to_chars, fixed precision).

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace vgrade {

/// Appends `value` with exactly `decimals` digits after the point. Negative zero prints as 0.
inline void append_fixed(std::string& out, double value, int decimals) {
  char buf[512];  // fixed notation of a double up to 1.8e308 needs 309 digits before the point
  const double scale = std::pow(10.0, decimals);
  const double scaled = value * scale;
  double rounded = std::isfinite(scaled) ? std::nearbyint(scaled) / scale : value;
  if (rounded == 0.0) rounded = 0.0;  // drop the sign of -0.0
  auto res = std::to_chars(buf, buf + sizeof buf, rounded, std::chars_format::fixed, decimals);
  // Too long even for buf (absurd `decimals`): shortest round-trip form, never garbage.
  if (res.ec != std::errc{}) res = std::to_chars(buf, buf + sizeof buf, rounded);
  out.append(buf, res.ptr);
}

inline std::string format_fixed(double value, int decimals) {
  std::string s;
  append_fixed(s, value, decimals);
  return s;
}

/// `value` with up to `significant` significant digits, fixed or scientific as `%g` picks:
/// for messages, where 1e30 reads better than thirty-one digits.
inline std::string format_g(double value, int significant = 6) {
  char buf[64];
  const auto res =
      std::to_chars(buf, buf + sizeof buf, value, std::chars_format::general, significant);
  return std::string(buf, res.ptr);
}

}  // namespace vgrade
