#pragma once
/// \file slice_settings.hpp
/// The `--set key=value` table of `vgrade slice`: every RegionSettings and GcodeOptions field
/// by its C++ name, plus the nominal values of the dialect's channels (`esp`, `power_w`).

#include <string>
#include <string_view>
#include <vector>

#include "engine/region_settings.hpp"
#include "io/gcode_writer.hpp"

namespace vgrade::cli {

/// Everything `--set` can change. Defaults are the structs' in-class defaults.
struct SliceSettings {
  RegionSettings region;
  io::GcodeOptions gcode;
  double esp_nominal = 1.0;        ///< ded-esp: nominal ESP set-point (dimensionless)
  double power_w_nominal = 1000.0; ///< laser-power: nominal laser power, W
};

/// Applies one `key=value` assignment (whitespace around key and value is not trimmed).
/// Numbers are plain decimal (no locale), booleans true/false/1/0, enums by their lower-case
/// names, `\n` in start_code/end_code is a line break. Throws InputError("", "--set", ...)
/// naming the key, and listing the valid keys when the key is unknown.
void apply_setting(SliceSettings& settings, std::string_view assignment);

/// Every key `apply_setting` accepts, in table order.
std::vector<std::string> setting_keys();

}  // namespace vgrade::cli
