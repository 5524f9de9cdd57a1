#include "tools/slice_settings.hpp"

#include <charconv>
#include <cmath>

#include "core/error.hpp"

namespace vgrade::cli {

namespace {

constexpr const char* kEspKey = "channels.esp.nominal";
constexpr const char* kPowerKey = "channels.power_w.nominal";

double parse_nominal(const std::string& key, const std::string& value) {
  double v = 0.0;
  const auto res = std::from_chars(value.data(), value.data() + value.size(), v);
  if (value.empty() || res.ec != std::errc() || res.ptr != value.data() + value.size() ||
      !std::isfinite(v) || std::fabs(v) > 1e9)
    throw InputError("--set", key, "expected a number in [-1e9, 1e9], got '" + value + "'");
  return v;
}

}  // namespace

void apply_settings(SliceSettings& settings, std::span<const std::string> assignments) {
  std::vector<std::string> rest;
  for (const std::string& a : assignments) {
    const std::size_t eq = a.find('=');
    const std::string key = a.substr(0, eq);
    if (eq != std::string::npos && key == kEspKey)
      settings.esp_nominal = parse_nominal(key, a.substr(eq + 1));
    else if (eq != std::string::npos && key == kPowerKey)
      settings.power_w_nominal = parse_nominal(key, a.substr(eq + 1));
    else
      rest.push_back(a);
  }
  try {
    io::apply_assignments(settings.job, rest);
  } catch (const InputError& e) {
    if (e.message().rfind("unknown key", 0) != 0 && e.message().rfind("expected key=value", 0) != 0)
      throw;
    std::string keys;
    for (const std::string& k : setting_keys()) keys += (keys.empty() ? "" : ", ") + k;
    const std::string head = e.message().substr(0, e.message().find("; valid keys: "));
    throw InputError(e.source(), e.field(), head + "; valid keys: " + keys);
  }
}

std::vector<std::string> setting_keys() {
  std::vector<std::string> keys = io::assignable_keys();
  keys.push_back(kEspKey);
  keys.push_back(kPowerKey);
  return keys;
}

}  // namespace vgrade::cli
