#include "io/gcode_dialect.hpp"

#include "core/error.hpp"

namespace vgrade::io {

std::string_view to_string(GcodeDialect dialect) {
  switch (dialect) {
    case GcodeDialect::DedEsp: return "ded-esp";
    case GcodeDialect::LaserPower: return "laser-power";
    case GcodeDialect::Marlin: return "marlin";
  }
  return "unknown";
}

GcodeDialect parse_gcode_dialect(std::string_view name) {
  for (GcodeDialect d : {GcodeDialect::DedEsp, GcodeDialect::LaserPower, GcodeDialect::Marlin})
    if (name == to_string(d)) return d;
  throw InputError(Param::Dialect, "",
                   "'" + std::string(name) +
                       "' is an unknown G-code dialect (expected ded-esp, laser-power or marlin)");
}

std::string_view to_string(GcodeTypeNames names) {
  return names == GcodeTypeNames::Prusa ? "prusa" : "cura";
}

GcodeTypeNames parse_gcode_type_names(std::string_view name) {
  if (name == "prusa") return GcodeTypeNames::Prusa;
  if (name == "cura") return GcodeTypeNames::Cura;
  throw InputError("--gcode-types", std::string(name),
                   "unknown ;TYPE: convention (expected prusa or cura)");
}

std::string_view type_comment(PathKind kind, GcodeTypeNames names) {
  const bool prusa = names == GcodeTypeNames::Prusa;
  switch (kind) {
    case PathKind::OuterPerimeter: return prusa ? "External perimeter" : "WALL-OUTER";
    case PathKind::Inset: return prusa ? "Perimeter" : "WALL-INNER";
    case PathKind::Skin: return prusa ? "Solid infill" : "SKIN";
    case PathKind::Infill: return prusa ? "Internal infill" : "FILL";
    case PathKind::Skeleton: return prusa ? "Gap fill" : "WALL-INNER";
    case PathKind::Travel: return "";
  }
  return "";
}

std::optional<PathKind> path_kind_from_type_comment(std::string_view text) {
  struct Entry {
    std::string_view text;
    PathKind kind;
  };
  static constexpr Entry kEntries[] = {
      {"External perimeter", PathKind::OuterPerimeter},
      {"Perimeter", PathKind::Inset},
      {"Overhang perimeter", PathKind::Inset},
      {"Solid infill", PathKind::Skin},
      {"Top solid infill", PathKind::Skin},
      {"Bridge infill", PathKind::Skin},
      {"Internal infill", PathKind::Infill},
      {"Gap fill", PathKind::Skeleton},
      {"WALL-OUTER", PathKind::OuterPerimeter},
      {"WALL-INNER", PathKind::Inset},
      {"SKIN", PathKind::Skin},
      {"FILL", PathKind::Infill},
  };
  for (const Entry& e : kEntries)
    if (e.text == text) return e.kind;
  return std::nullopt;
}

DialectRules dialect_rules(GcodeDialect dialect, int esp_decimals, int power_decimals) {
  DialectRules r;
  r.dialect = dialect;
  switch (dialect) {
    case GcodeDialect::DedEsp:
      r.every_move_xyz = true;
      r.process_codes = true;
      r.process_on_code = "M3";
      r.process_off_code = "M5";
      r.type_names = GcodeTypeNames::Cura;
      r.words.push_back({"esp", "ESP", esp_decimals, true, true});
      r.start_code = "G21 ; millimetres\nG90 ; absolute coordinates";
      r.end_code = "M30 ; end of program";
      break;
    case GcodeDialect::LaserPower:
      r.process_codes = true;
      r.process_on_code = "M3";
      r.process_off_code = "M5";
      r.type_names = GcodeTypeNames::Cura;
      r.words.push_back({"power_w", "S", power_decimals, false, true});
      r.start_code = "G21 ; millimetres\nG90 ; absolute coordinates\nM5 ; laser off";
      r.end_code = "M5 ; laser off\nM30 ; end of program";
      break;
    case GcodeDialect::Marlin:
      r.extrusion = true;
      r.type_names = GcodeTypeNames::Prusa;
      r.start_code = "G21 ; millimetres\nG90 ; absolute coordinates\nG28 ; home all axes";
      r.end_code = "M107 ; fan off\nM104 S0 ; hotend off\nM140 S0 ; bed off\nM84 ; motors off";
      break;
  }
  return r;
}

}  // namespace vgrade::io
