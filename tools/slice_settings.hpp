#pragma once
/// \file slice_settings.hpp
/// The settings of `vgrade slice`: a job's `process` and `output` groups with the job file's
/// defaults (io/settings_table.hpp), changed by the named options and `--set key=value` with
/// the job keys, plus the nominal values of the dialect's channels (`channels.esp.nominal`,
/// `channels.power_w.nominal`, as a job would give them).

#include <span>
#include <string>
#include <vector>

#include "io/settings_table.hpp"

namespace vgrade::cli {

/// Everything `--set` can change. Defaults are the job file's.
struct SliceSettings {
  io::CommandLineSettings job;      ///< `process` and `output`
  double esp_nominal = 1.0;         ///< ded-esp: nominal ESP set-point (dimensionless)
  double power_w_nominal = 1000.0;  ///< laser-power: nominal laser power, W
};

/// Applies `key=value` assignments in order (whitespace is not trimmed): the two channel
/// nominals here, every other key through io::apply_assignments. Throws InputError("--set",
/// key, ...) naming the key, and listing the valid keys when the key is unknown.
void apply_settings(SliceSettings& settings, std::span<const std::string> assignments);

/// Every key `apply_settings` accepts, in table order.
std::vector<std::string> setting_keys();

}  // namespace vgrade::cli
