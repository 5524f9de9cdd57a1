#include "tools/slice_settings.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <utility>

#include "core/error.hpp"

namespace vgrade::cli {

namespace {

using Setter = std::function<void(SliceSettings&, std::string_view key, std::string_view value)>;

struct SettingEntry {
  const char* key;
  Setter set;
};

[[noreturn]] void bad_value(std::string_view key, std::string_view value, const char* expected) {
  throw InputError("--set", std::string(key),
                   "expected " + std::string(expected) + ", got '" + std::string(value) + "'");
}

double parse_double(std::string_view key, std::string_view value) {
  double v = 0.0;
  const auto res = std::from_chars(value.data(), value.data() + value.size(), v);
  if (value.empty() || res.ec != std::errc() || res.ptr != value.data() + value.size() ||
      !std::isfinite(v))
    bad_value(key, value, "a finite number");
  return v;
}

int parse_int(std::string_view key, std::string_view value) {
  int v = 0;
  const auto res = std::from_chars(value.data(), value.data() + value.size(), v);
  if (value.empty() || res.ec != std::errc() || res.ptr != value.data() + value.size())
    bad_value(key, value, "an integer");
  return v;
}

bool parse_bool(std::string_view key, std::string_view value) {
  if (value == "true" || value == "1") return true;
  if (value == "false" || value == "0") return false;
  bad_value(key, value, "true, false, 1 or 0");
}

std::string parse_code_block(std::string_view value) {
  std::string out;
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (value[i] == '\\' && i + 1 < value.size() && value[i + 1] == 'n') {
      out += '\n';
      ++i;
    } else {
      out += value[i];
    }
  }
  return out;
}

template <class Member>
SettingEntry number(const char* key, Member member) {
  return {key, [member](SliceSettings& s, std::string_view k, std::string_view v) {
            std::invoke(member, s) = parse_double(k, v);
          }};
}
template <class Member>
SettingEntry integer(const char* key, Member member) {
  return {key, [member](SliceSettings& s, std::string_view k, std::string_view v) {
            std::invoke(member, s) = parse_int(k, v);
          }};
}
template <class Member>
SettingEntry boolean(const char* key, Member member) {
  return {key, [member](SliceSettings& s, std::string_view k, std::string_view v) {
            std::invoke(member, s) = parse_bool(k, v);
          }};
}
template <class Member>
SettingEntry text(const char* key, Member member) {
  return {key, [member](SliceSettings& s, std::string_view, std::string_view v) {
            std::invoke(member, s) = parse_code_block(v);
          }};
}

// Accessors into the nested structs, so the table lists each field once.
#define REGION(field) [](SliceSettings& s) -> auto& { return s.region.field; }
#define GCODE(field) [](SliceSettings& s) -> auto& { return s.gcode.field; }

const std::vector<SettingEntry>& table() {
  static const std::vector<SettingEntry> entries = {
      // RegionSettings
      number("bead_width_mm", REGION(bead_width_mm)),
      integer("perimeters", REGION(perimeters)),
      number("infill_density", REGION(infill_density)),
      number("infill_angle_deg", REGION(infill_angle_deg)),
      {"infill_pattern",
       [](SliceSettings& s, std::string_view k, std::string_view v) {
         if (v == "lines")
           s.region.infill_pattern = InfillPattern::Lines;
         else if (v == "grid")
           s.region.infill_pattern = InfillPattern::Grid;
         else
           bad_value(k, v, "lines or grid");
       }},
      boolean("alternate_angle", REGION(alternate_angle)),
      integer("top_solid_layers", REGION(top_solid_layers)),
      integer("bottom_solid_layers", REGION(bottom_solid_layers)),
      boolean("zigzag", REGION(zigzag)),
      boolean("outer_perimeter_first", REGION(outer_perimeter_first)),
      number("perimeter_speed_mm_s", REGION(perimeter_speed_mm_s)),
      number("infill_speed_mm_s", REGION(infill_speed_mm_s)),
      number("skin_speed_mm_s", REGION(skin_speed_mm_s)),
      {"travel_speed_mm_s",
       // One travel speed: the planner's and the writer's inserted moves agree.
       [](SliceSettings& s, std::string_view k, std::string_view v) {
         s.region.travel_speed_mm_s = parse_double(k, v);
         s.gcode.travel_speed_mm_s = s.region.travel_speed_mm_s;
       }},
      boolean("skeleton", REGION(skeleton)),
      number("min_feature_width_mm", REGION(min_feature_width_mm)),
      number("min_path_length_mm", REGION(min_path_length_mm)),
      number("min_area_mm2", REGION(min_area_mm2)),
      number("simplify_tolerance_mm", REGION(simplify_tolerance_mm)),
      // Channels
      number("esp", [](SliceSettings& s) -> auto& { return s.esp_nominal; }),
      number("power_w", [](SliceSettings& s) -> auto& { return s.power_w_nominal; }),
      // GcodeOptions
      integer("coordinate_decimals", GCODE(coordinate_decimals)),
      integer("feed_decimals", GCODE(feed_decimals)),
      integer("esp_decimals", GCODE(esp_decimals)),
      integer("power_decimals", GCODE(power_decimals)),
      {"type_names",
       [](SliceSettings& s, std::string_view k, std::string_view v) {
         if (v == "prusa")
           s.gcode.type_names = io::GcodeTypeNames::Prusa;
         else if (v == "cura")
           s.gcode.type_names = io::GcodeTypeNames::Cura;
         else
           bad_value(k, v, "prusa or cura");
       }},
      text("process_on_code", GCODE(process_on_code)),
      text("process_off_code", GCODE(process_off_code)),
      number("z_hop_mm", GCODE(z_hop_mm)),
      number("filament_diameter_mm", GCODE(filament_diameter_mm)),
      boolean("relative_extrusion", GCODE(relative_extrusion)),
      {"bead_area",
       [](SliceSettings& s, std::string_view k, std::string_view v) {
         if (v == "stadium")
           s.gcode.bead_area = io::BeadArea::Stadium;
         else if (v == "rectangle")
           s.gcode.bead_area = io::BeadArea::Rectangle;
         else
           bad_value(k, v, "stadium or rectangle");
       }},
      integer("extrusion_decimals", GCODE(extrusion_decimals)),
      number("retract_length_mm", GCODE(retract_length_mm)),
      number("retract_speed_mm_s", GCODE(retract_speed_mm_s)),
      number("retract_min_travel_mm", GCODE(retract_min_travel_mm)),
      number("hotend_temperature_c", GCODE(hotend_temperature_c)),
      number("bed_temperature_c", GCODE(bed_temperature_c)),
      {"start_code",
       [](SliceSettings& s, std::string_view, std::string_view v) {
         s.gcode.start_code = parse_code_block(v);
       }},
      {"end_code",
       [](SliceSettings& s, std::string_view, std::string_view v) {
         s.gcode.end_code = parse_code_block(v);
       }},
      boolean("header", GCODE(header)),
      text("generator", GCODE(generator)),
  };
  return entries;
}

#undef REGION
#undef GCODE

std::string joined_keys() {
  std::string out;
  for (const SettingEntry& e : table()) {
    if (!out.empty()) out += ", ";
    out += e.key;
  }
  return out;
}

}  // namespace

void apply_setting(SliceSettings& settings, std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw InputError("--set", "",
                     "expected key=value, got '" + std::string(assignment) +
                         "'; valid keys: " + joined_keys());
  const std::string_view key = assignment.substr(0, eq);
  const std::string_view value = assignment.substr(eq + 1);
  for (const SettingEntry& e : table())
    if (key == e.key) {
      e.set(settings, key, value);
      return;
    }
  throw InputError("--set", std::string(key), "unknown key; valid keys: " + joined_keys());
}

std::vector<std::string> setting_keys() {
  std::vector<std::string> keys;
  for (const SettingEntry& e : table()) keys.emplace_back(e.key);
  return keys;
}

}  // namespace vgrade::cli
