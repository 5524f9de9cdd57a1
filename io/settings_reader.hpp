#pragma once
/// \file settings_reader.hpp
/// Internal to io/: reads one settings group of a job (an already parsed JSON object) through
/// the table of io/settings_table.hpp. Includes nlohmann, so only .cpp files include it.

#include <functional>
#include <string>

#include "fields/field_spec.hpp"
#include "io/json_checks.hpp"
#include "io/settings_table.hpp"

namespace vgrade::io {

/// Where the values of each group go; only the one of the group read must be set.
struct SettingTargets {
  ProcessSettings* process = nullptr;
  RegionOverrides* region = nullptr;
  OutputSettings* output = nullptr;
  fields::SdfSettings* fields = nullptr;
};

/// Reports a bad value at a JSON path; must throw (the job reader adds the line and column).
using SettingFail = std::function<void(const std::string& path, const std::string& message)>;

/// Checks that `object` is an object of known keys of `group` (nested groups such as `speeds`
/// included) and sets every key it holds, in table order, on top of what the target holds.
/// `path` is the object's JSON path ("process", "parts[2].settings"; empty: keys are named
/// bare). Output keys of another dialect than the one read (or already set) are refused.
void read_settings(SettingGroup group, const json_checks::Json& object, const std::string& path,
                   SettingTargets targets, const SettingFail& fail);

}  // namespace vgrade::io
