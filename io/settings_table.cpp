#include "io/settings_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <type_traits>
#include <utility>

#include "core/error.hpp"
#include "io/settings_reader.hpp"

namespace vgrade::io {

namespace {

using namespace json_checks;

// ---------------------------------------------------------------------------------------------
// The table: one row per key, with the setter that reads the JSON value into the target.

using Setter = SettingSetter;

struct Row {
  SettingInfo info;
  Setter set;

  Row&& only(std::vector<GcodeDialect> dialects) && {
    info.dialects = std::move(dialects);
    return std::move(*this);
  }
  Row&& not_in_slice(std::string reason) && {
    info.slice_refusal = std::move(reason);
    return std::move(*this);
  }
  Row&& with_default(std::string text) && {
    info.default_text = std::move(text);
    return std::move(*this);
  }
};

template <class T>
T& target(SettingTargets& t);
template <>
ProcessSettings& target(SettingTargets& t) {
  return *t.process;
}
template <>
RegionOverrides& target(SettingTargets& t) {
  return *t.region;
}
template <>
OutputSettings& target(SettingTargets& t) {
  return *t.output;
}
template <>
fields::SdfSettings& target(SettingTargets& t) {
  return *t.fields;
}

template <class T>
constexpr SettingGroup group_of() {
  if constexpr (std::is_same_v<T, ProcessSettings>) return SettingGroup::Process;
  if constexpr (std::is_same_v<T, RegionOverrides>) return SettingGroup::Region;
  if constexpr (std::is_same_v<T, OutputSettings>) return SettingGroup::Output;
  return SettingGroup::Fields;
}

template <class T>
T& defaults() {
  static T d{};
  return d;
}

template <class T>
std::string member_name(const std::string& member) {
  if constexpr (std::is_same_v<T, ProcessSettings>) return "ProcessSettings::" + member;
  if constexpr (std::is_same_v<T, RegionOverrides>) return "RegionOverrides::" + member;
  if constexpr (std::is_same_v<T, OutputSettings>) return "OutputSettings::" + member;
  return "fields::SdfSettings::" + member;
}

template <class T>
SettingInfo info(std::string key, const std::string& member, SettingType type, std::string unit,
                 std::string doc) {
  SettingInfo i;
  i.group = group_of<T>();
  i.key = std::move(key);
  i.member = member_name<T>(member);
  i.type = type;
  i.unit = std::move(unit);
  i.doc = std::move(doc);
  return i;
}

void set_range(SettingInfo& i, const Range& r) {
  i.min = r.lo;
  i.max = r.hi;
  i.min_open = r.lo_open;
  i.max_open = r.hi_open;
}

Range range_of(const SettingInfo& i) { return {i.min, i.max, i.min_open, i.max_open}; }

template <class V>
std::string text_of(const V& v) {
  if constexpr (std::is_same_v<V, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_arithmetic_v<V>) {
    return format_number(static_cast<double>(v));
  } else {
    return "";
  }
}

/// A number (Access: T& → double& or std::optional<double>&).
template <class T, class Access>
Row number(std::string key, const std::string& member, Access access, Range range, std::string unit,
           std::string doc) {
  Row row{
      info<T>(std::move(key), member, SettingType::Number, std::move(unit), std::move(doc)),
      [access](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
               const SettingInfo& i) { access(target<T>(t)) = r.number(j, path, range_of(i)); }};
  set_range(row.info, range);
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, double>) row.info.default_text = text_of(access(defaults<T>()));
  return row;
}

template <class T, class Access>
Row fraction(std::string key, const std::string& member, Access access, std::string doc) {
  Row row{info<T>(std::move(key), member, SettingType::Fraction, "", std::move(doc)),
          [access](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
                   const SettingInfo&) { access(target<T>(t)) = r.fraction(j, path); }};
  set_range(row.info, Range::closed(0, 1));
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, double>) row.info.default_text = text_of(access(defaults<T>()));
  return row;
}

template <class T, class Access>
Row integer(std::string key, const std::string& member, Access access, int lo, int hi,
            std::string unit, std::string doc) {
  Row row{info<T>(std::move(key), member, SettingType::Integer, std::move(unit), std::move(doc)),
          [access](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
                   const SettingInfo& i) {
            access(target<T>(t)) =
                r.integer(j, path, static_cast<int>(i.min), static_cast<int>(i.max));
          }};
  set_range(row.info, Range::closed(lo, hi));
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, int>) row.info.default_text = text_of(access(defaults<T>()));
  return row;
}

template <class T, class Access>
Row boolean(std::string key, const std::string& member, Access access, std::string doc) {
  Row row{info<T>(std::move(key), member, SettingType::Boolean, "", std::move(doc)),
          [access](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
                   const SettingInfo&) { access(target<T>(t)) = r.boolean(j, path); }};
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, bool>) row.info.default_text = text_of(access(defaults<T>()));
  return row;
}

/// One of `names` (an enum value each); names in `unsupported` are listed and refused.
template <class T, class E, class Access>
Row choice(std::string key, const std::string& member, Access access,
           std::vector<std::pair<std::string, E>> names, std::vector<std::string> unsupported,
           std::string doc) {
  Row row{info<T>(std::move(key), member, SettingType::Choice, "", std::move(doc)),
          [access, names](SettingTargets& t, const Json& j, const std::string& path,
                          const ValueReader& r, const SettingInfo& i) {
            access(target<T>(t)) = names[r.choice(j, path, i)].second;
          }};
  for (const auto& [n, e] : names) row.info.choices.push_back(n);
  for (std::string& n : unsupported) row.info.choices.push_back(n);
  row.info.unsupported = std::move(unsupported);
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, E>)
    for (const auto& [n, e] : names)
      if (e == access(defaults<T>())) row.info.default_text = n;
  return row;
}

template <class T, class Access>
Row text(std::string key, const std::string& member, Access access, std::size_t max_length,
         std::string doc) {
  Row row{info<T>(std::move(key), member, SettingType::Text, "", std::move(doc)),
          [access, max_length](SettingTargets& t, const Json& j, const std::string& path,
                               const ValueReader& r, const SettingInfo&) {
            access(target<T>(t)) = r.string(j, path, max_length);
          }};
  using V = std::remove_reference_t<decltype(access(defaults<T>()))>;
  if constexpr (std::is_same_v<V, std::string>)
    row.info.default_text = "`\"" + access(defaults<T>()) + "\"`";
  return row;
}

template <class T, class Access>
Row code_block(std::string key, const std::string& member, Access access, std::string doc) {
  return {info<T>(std::move(key), member, SettingType::CodeBlock, "", std::move(doc)),
          [access](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
                   const SettingInfo&) { access(target<T>(t)) = r.code_block(j, path); }};
}

#define ACCESS(T, expr) \
  [](T & s) -> auto& { return s.expr; }
#define PROCESS(expr) ACCESS(ProcessSettings, expr)
#define REGION(expr) ACCESS(RegionOverrides, expr)
#define OUTPUT(expr) ACCESS(OutputSettings, expr)
#define FIELDS(expr) ACCESS(fields::SdfSettings, expr)

constexpr const char* kGradingOnly =
    "vgrade slice grades no channels; set it in a job file (vgrade run)";

std::vector<Row> process_rows() {
  using P = ProcessSettings;
  const Range length100 = Range::positive(100);
  const Range speed = Range::positive(10000);
  std::vector<Row> rows;
  rows.push_back(number<P>("layer_height_mm", "layer_height_mm", PROCESS(layer_height_mm),
                           length100, "mm", "layer thickness along the slicing direction")
                     .not_in_slice("given by --layer-height"));
  rows.push_back(number<P>("first_layer_height_mm", "first_layer_height_mm",
                           PROCESS(first_layer_height_mm), length100, "mm",
                           "thickness of the first layer")
                     .with_default("= layer_height_mm")
                     .not_in_slice("given by --first-layer-height"));
  rows.push_back(number<P>("bead_width_mm", "bead_width_mm", PROCESS(bead_width_mm), length100,
                           "mm", "nominal bead (extrusion) width, also the perimeter pitch"));
  rows.push_back(integer<P>("perimeters", "perimeters", PROCESS(perimeters), 0, 100, "",
                            "closed loops along every contour and hole"));
  rows.push_back(boolean<P>("outer_perimeter_first", "outer_perimeter_first",
                            PROCESS(outer_perimeter_first),
                            "print the outermost loop before the insets (false: after them)"));
  rows.push_back(fraction<P>("infill_density", "infill_density", PROCESS(infill_density),
                             "sparse infill fill ratio; 1 = solid, 0 = none"));
  rows.push_back(number<P>("infill_angle_deg", "infill_angle_deg", PROCESS(infill_angle_deg),
                           Range::closed(-360, 360), "deg",
                           "raster direction of layer 0's infill, from +X counter-clockwise"));
  rows.push_back(choice<P, InfillPattern>(
      "infill_pattern", "infill_pattern", PROCESS(infill_pattern),
      {{"lines", InfillPattern::Lines}, {"grid", InfillPattern::Grid}}, {"concentric"},
      "`lines`: one direction per layer; `grid`: two "
      "perpendicular directions every layer"));
  rows.push_back(boolean<P>("alternate_angle", "alternate_angle", PROCESS(alternate_angle),
                            "turn the sparse infill by 90° on every odd layer"));
  rows.push_back(boolean<P>("zigzag", "zigzag", PROCESS(zigzag),
                            "connect neighbouring raster lines along the boundary"));
  rows.push_back(integer<P>("top_solid_layers", "top_solid_layers", PROCESS(top_solid_layers), 0,
                            1000, "", "solid skin layers under a top surface"));
  rows.push_back(integer<P>("bottom_solid_layers", "bottom_solid_layers",
                            PROCESS(bottom_solid_layers), 0, 1000, "",
                            "solid skin layers over a bottom surface"));
  rows.push_back(number<P>("speeds.outer_perimeter_mm_s", "speeds.outer_perimeter_mm_s",
                           PROCESS(speeds.outer_perimeter_mm_s), speed, "mm/s",
                           "the outermost loop of every contour and hole"));
  rows.push_back(number<P>("speeds.perimeter_mm_s", "speeds.perimeter_mm_s",
                           PROCESS(speeds.perimeter_mm_s), speed, "mm/s",
                           "inner loops (insets), a settings part's loops, thin-wall beads"));
  rows.push_back(number<P>("speeds.infill_mm_s", "speeds.infill_mm_s", PROCESS(speeds.infill_mm_s),
                           speed, "mm/s", "sparse infill"));
  rows.push_back(number<P>("speeds.skin_mm_s", "speeds.skin_mm_s", PROCESS(speeds.skin_mm_s), speed,
                           "mm/s", "solid top and bottom skin"));
  rows.push_back(number<P>("speeds.first_layer_mm_s", "speeds.first_layer_mm_s",
                           PROCESS(speeds.first_layer_mm_s), Range::non_negative(10000), "mm/s",
                           "every deposition move of layer 0 (0 = each kind's own speed)"));
  rows.push_back(boolean<P>("skeleton", "skeleton", PROCESS(skeleton),
                            "walls too thin for two beads become open medial-axis beads"));
  rows.push_back(number<P>("min_feature_width_mm", "min_feature_width_mm",
                           PROCESS(min_feature_width_mm), Range::non_negative(100), "mm",
                           "thin parts narrower than this are not printed; < bead_width_mm")
                     .with_default("min(0.15, 0.3 × bead_width_mm)"));
  rows.push_back(number<P>("min_path_length_mm", "min_path_length_mm", PROCESS(min_path_length_mm),
                           Range::non_negative(1000), "mm",
                           "shorter deposition paths are dropped"));
  rows.push_back(number<P>("min_area_mm2", "min_area_mm2", PROCESS(min_area_mm2),
                           Range::non_negative(1e6), "mm²",
                           "smaller islands, thin regions and skins are dropped"));
  rows.push_back(number<P>("simplify_tolerance_mm", "simplify_tolerance_mm",
                           PROCESS(simplify_tolerance_mm), Range::non_negative(10), "mm",
                           "slice outlines are simplified this much before planning (0 = keep "
                           "every vertex); < bead_width_mm / 2"));
  rows.push_back(
      Row{info<P>("slicing_direction", "slicing_direction", SettingType::Direction, "",
                  "build direction in the job frame, normalised"),
          [](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
             const SettingInfo&) { t.process->slicing_direction = r.direction(j, path); }}
          .with_default("`[0, 0, 1]`")
          .not_in_slice("given by --direction"));
  rows.push_back(number<P>("min_segment_mm", "min_segment_mm", PROCESS(min_segment_mm),
                           Range::positive(1000), "mm", "shortest graded sub-segment")
                     .not_in_slice(kGradingOnly));
  rows.push_back(number<P>("lead_mm", "lead_mm", PROCESS(lead_mm), Range::non_negative(1000), "mm",
                           "set-point changes are issued this far ahead")
                     .not_in_slice(kGradingOnly));
  rows.push_back(number<P>("latency_s", "latency_s", PROCESS(latency_s), Range::non_negative(100),
                           "s",
                           "controller latency: each change is also issued latency × speed ahead")
                     .not_in_slice(kGradingOnly));
  rows.push_back(number<P>("setpoint_ramp_mm", "setpoint_ramp_mm", PROCESS(setpoint_ramp_mm),
                           Range::non_negative(1000), "mm",
                           "a step between two values becomes a staircase ramp this long, "
                           "centred on the boundary (steps ≤ 2 × the channel's tolerance, each "
                           "≥ min_segment_mm)")
                     .not_in_slice(kGradingOnly));
  return rows;
}

std::vector<Row> region_rows() {
  using R = RegionOverrides;
  std::vector<Row> rows;
  rows.push_back(fraction<R>("infill_density", "infill_density", REGION(infill_density),
                             "sparse infill fill ratio inside the region")
                     .with_default("process value"));
  rows.push_back(number<R>("infill_angle_deg", "infill_angle_deg", REGION(infill_angle_deg),
                           Range::closed(-360, 360), "deg",
                           "infill direction inside the region (alternation still applies)")
                     .with_default("process value"));
  rows.push_back(integer<R>("perimeters", "perimeters", REGION(perimeters), 0, 100, "",
                            "extra closed loops inside the region's piece of the infill area")
                     .with_default("0"));
  rows.push_back(boolean<R>("infill", "infill", REGION(infill),
                            "false: neither skin nor sparse infill inside the region")
                     .with_default("true"));
  return rows;
}

std::vector<Row> output_rows() {
  using O = OutputSettings;
  const std::vector<GcodeDialect> directed = {GcodeDialect::DedEsp, GcodeDialect::LaserPower};
  const std::vector<GcodeDialect> marlin = {GcodeDialect::Marlin};
  std::vector<Row> rows;
  rows.push_back(choice<O, GcodeDialect>("dialect", "gcode.dialect", OUTPUT(gcode.dialect),
                                         {{"ded-esp", GcodeDialect::DedEsp},
                                          {"laser-power", GcodeDialect::LaserPower},
                                          {"marlin", GcodeDialect::Marlin}},
                                         {}, "the machine family the G-code is for"));
  rows.push_back(Row{info<O>("gcode_file", "gcode_file", SettingType::Text, "",
                             "plain file name inside the output folder"),
                     [](SettingTargets& t, const Json& j, const std::string& path,
                        const ValueReader& r, const SettingInfo&) {
                       std::string f = r.string(j, path, 255);
                       if (f.empty() || f.find('/') != std::string::npos ||
                           f.find('\\') != std::string::npos || f == "." || f == "..")
                         r.fail(path, "must be a plain file name (no folders)");
                       t.output->gcode_file = std::move(f);
                     }}
                     .with_default("`<name>.gcode`")
                     .not_in_slice("vgrade slice writes to -o FILE"));
  rows.push_back(integer<O>("coordinate_decimals", "gcode.coordinate_decimals",
                            OUTPUT(gcode.coordinate_decimals), 0, 9, "",
                            "digits after the point of X, Y, Z"));
  rows.push_back(integer<O>("feed_decimals", "gcode.feed_decimals", OUTPUT(gcode.feed_decimals), 0,
                            6, "", "digits after the point of F (mm/min)"));
  rows.push_back(Row{
      info<O>("channel_words", "gcode.channel_words", SettingType::ChannelWords, "",
              "channel → word mapping: `word` upper-case letters (≤ 8), "
              "`decimals` [0, 9] (2), `every_move` (true), `required` (true)"),
      [](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
         const SettingInfo&) {
        t.output->gcode.channel_words = r.channel_words(j, path);
      }}.with_default("dialect's"));
  rows.push_back(choice<O, std::optional<GcodeTypeNames>>(
                     "type_names", "gcode.type_names", OUTPUT(gcode.type_names),
                     {{"prusa", GcodeTypeNames::Prusa}, {"cura", GcodeTypeNames::Cura}}, {},
                     "which viewer's `;TYPE:` names are written")
                     .with_default("dialect's"));
  rows.push_back(number<O>("travel_speed_mm_s", "gcode.travel_speed_mm_s",
                           OUTPUT(gcode.travel_speed_mm_s), Range::non_negative(10000), "mm/s",
                           "feed of travel moves, planned and inserted (0 = rapid, no F)"));
  rows.push_back(number<O>("z_hop_mm", "gcode.z_hop_mm", OUTPUT(gcode.z_hop_mm),
                           Range::non_negative(1000), "mm",
                           "extra lift above the higher end of every inserted travel move"));
  rows.push_back(code_block<O>("start_code", "gcode.start_code", OUTPUT(gcode.start_code),
                               "start block; an array of lines is joined with `\\n`")
                     .with_default("dialect's"));
  rows.push_back(code_block<O>("end_code", "gcode.end_code", OUTPUT(gcode.end_code),
                               "end block; an array of lines is joined with `\\n`")
                     .with_default("dialect's"));
  rows.push_back(
      boolean<O>("header", "gcode.header", OUTPUT(gcode.header), "summary comments at the top"));
  rows.push_back(text<O>("generator", "gcode.generator", OUTPUT(gcode.generator), 256,
                         "the generator named in the header comments"));
  rows.push_back(text<O>("process_on_code", "gcode.process_on_code", OUTPUT(gcode.process_on_code),
                         256, "line before every deposition path (empty = the dialect's, `M3`)")
                     .only(directed));
  rows.push_back(text<O>("process_off_code", "gcode.process_off_code",
                         OUTPUT(gcode.process_off_code), 256,
                         "line after every deposition path (empty = the dialect's, `M5`)")
                     .only(directed));
  rows.push_back(integer<O>("esp_decimals", "gcode.esp_decimals", OUTPUT(gcode.esp_decimals), 0, 9,
                            "", "digits of the default ESP word")
                     .only({GcodeDialect::DedEsp}));
  rows.push_back(integer<O>("power_decimals", "gcode.power_decimals", OUTPUT(gcode.power_decimals),
                            0, 9, "", "digits of the default S word (watts)")
                     .only({GcodeDialect::LaserPower}));
  rows.push_back(number<O>("filament_diameter_mm", "gcode.filament_diameter_mm",
                           OUTPUT(gcode.filament_diameter_mm), Range::positive(50), "mm",
                           "feedstock diameter (E = bead volume / filament area)")
                     .only(marlin));
  rows.push_back(boolean<O>("relative_extrusion", "gcode.relative_extrusion",
                            OUTPUT(gcode.relative_extrusion),
                            "M83 relative E (false: M82 absolute)")
                     .only(marlin));
  rows.push_back(
      choice<O, BeadArea>("bead_area", "gcode.bead_area", OUTPUT(gcode.bead_area),
                          {{"stadium", BeadArea::Stadium}, {"rectangle", BeadArea::Rectangle}}, {},
                          "bead cross-section from width and layer height")
          .only(marlin));
  rows.push_back(integer<O>("extrusion_decimals", "gcode.extrusion_decimals",
                            OUTPUT(gcode.extrusion_decimals), 0, 9, "",
                            "digits after the point of E")
                     .only(marlin));
  rows.push_back(number<O>("retract_length_mm", "gcode.retract_length_mm",
                           OUTPUT(gcode.retract_length_mm), Range::non_negative(100), "mm",
                           "filament pulled back on travel (0 = no retraction)")
                     .only(marlin));
  rows.push_back(number<O>("retract_speed_mm_s", "gcode.retract_speed_mm_s",
                           OUTPUT(gcode.retract_speed_mm_s), Range::positive(1000), "mm/s",
                           "retraction feed")
                     .only(marlin));
  rows.push_back(number<O>("retract_min_travel_mm", "gcode.retract_min_travel_mm",
                           OUTPUT(gcode.retract_min_travel_mm), Range::non_negative(1e4), "mm",
                           "shorter travel moves are not retracted")
                     .only(marlin));
  rows.push_back(number<O>("hotend_temperature_c", "gcode.hotend_temperature_c",
                           OUTPUT(gcode.hotend_temperature_c), Range::closed(0, 500), "°C",
                           "set by the start block (0 = not set)")
                     .only(marlin));
  rows.push_back(number<O>("bed_temperature_c", "gcode.bed_temperature_c",
                           OUTPUT(gcode.bed_temperature_c), Range::closed(0, 200), "°C",
                           "set by the start block (0 = not set)")
                     .only(marlin));
  return rows;
}

std::vector<Row> fields_rows() {
  using F = fields::SdfSettings;
  std::vector<Row> rows;
  rows.push_back(number<F>("voxel_mm", "voxel_mm", FIELDS(voxel_mm), Range::closed(0.001, 100),
                           "mm",
                           "voxel size of every part's distance grid (a part's own "
                           "`voxel_mm` overrides it)"));
  // Before the two specific bands, which override it.
  rows.push_back(Row{
      info<F>("band_voxels", "exterior_band_voxels, interior_band_voxels", SettingType::Number,
              "voxels", "sets both bands below (a specific band overrides it)"),
      [](SettingTargets& t, const Json& j, const std::string& path, const ValueReader& r,
         const SettingInfo& i) {
        t.fields->exterior_band_voxels = t.fields->interior_band_voxels =
            r.number(j, path, range_of(i));
      }}.with_default("3"));
  set_range(rows.back().info, Range::closed(1, 1000));
  rows.push_back(number<F>("exterior_band_voxels", "exterior_band_voxels",
                           FIELDS(exterior_band_voxels), Range::closed(1, 1000), "voxels",
                           "narrow band outside the surface"));
  rows.push_back(number<F>("interior_band_voxels", "interior_band_voxels",
                           FIELDS(interior_band_voxels), Range::closed(1, 1000), "voxels",
                           "narrow band inside the surface"));
  rows.push_back(boolean<F>("fill_interior", "fill_interior", FIELDS(fill_interior),
                            "distances deep inside too (ramps far into a part)"));
  rows.push_back(boolean<F>("exact_sections", "exact_sections", FIELDS(exact_sections),
                            "`region` fields without a blend on closed parts, and the sign of "
                            "ramps and blends on them, from the part's exact cross-section at "
                            "each layer (false: from a distance grid)"));
  rows.push_back(boolean<F>("exact_distances", "exact_distances", FIELDS(exact_distances),
                            "a grid sample's distance is the exact distance to the mesh triangles "
                            "nearest it (false: trilinear between voxel centres)"));
  return rows;
}

#undef ACCESS
#undef PROCESS
#undef REGION
#undef OUTPUT
#undef FIELDS

struct Table {
  std::vector<SettingInfo> infos;
  std::vector<Setter> setters;
};

const Table& table() {
  static const Table t = [] {
    Table out;
    for (auto* make : {&process_rows, &region_rows, &output_rows, &fields_rows})
      for (Row& row : make()) {
        out.infos.push_back(std::move(row.info));
        out.setters.push_back(std::move(row.set));
      }
    return out;
  }();
  return t;
}

}  // namespace

// -------------------------------------------------------------------------------------------------

std::string_view to_string(SettingGroup group) {
  switch (group) {
    case SettingGroup::Process:
      return "process";
    case SettingGroup::Region:
      return "region";
    case SettingGroup::Output:
      return "output";
    case SettingGroup::Fields:
      return "fields";
  }
  return "?";
}

std::string_view to_string(SettingType type) {
  switch (type) {
    case SettingType::Number:
      return "number";
    case SettingType::Fraction:
      return "fraction";
    case SettingType::Integer:
      return "integer";
    case SettingType::Boolean:
      return "boolean";
    case SettingType::Choice:
      return "string";
    case SettingType::Text:
      return "string";
    case SettingType::CodeBlock:
      return "string or array of lines";
    case SettingType::Direction:
      return "`[x, y, z]`";
    case SettingType::ChannelWords:
      return "array of objects";
  }
  return "?";
}

std::span<const SettingInfo> settings_table() { return table().infos; }

std::span<const SettingSetter> setting_setters() { return table().setters; }

const SettingInfo* find_setting(SettingGroup group, std::string_view key) {
  for (const SettingInfo& i : table().infos)
    if (i.group == group && i.key == key) return &i;
  return nullptr;
}

namespace {

// Whole numbers in full ("1000000", not "1e+06"), others in their shortest form.
std::string doc_number(double v) {
  if (v != std::floor(v) || std::fabs(v) >= 1e15) return format_number(v);
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 0).ptr);
}

}  // namespace

std::string settings_markdown(SettingGroup group) {
  auto range_text = [](const SettingInfo& i) -> std::string {
    switch (i.type) {
      case SettingType::Number:
      case SettingType::Integer:
        return std::string(i.min_open ? "(" : "[") + doc_number(i.min) + ", " + doc_number(i.max) +
               (i.max_open ? ")" : "]");
      case SettingType::Fraction:
        return "[0, 1] or `\"0%\"`..`\"100%\"`";
      case SettingType::Boolean:
        return "`true`, `false`";
      case SettingType::Choice: {
        std::string s;
        for (const std::string& c : i.choices) {
          if (std::find(i.unsupported.begin(), i.unsupported.end(), c) != i.unsupported.end())
            continue;
          s += (s.empty() ? "`" : ", `") + c + "`";
        }
        for (const std::string& c : i.unsupported) s += "; `" + c + "`: not supported yet";
        return s;
      }
      case SettingType::Direction:
        return "non-zero";
      default:
        return "";
    }
  };
  auto default_text = [](const SettingInfo& i) {
    if (i.type == SettingType::Choice && !i.default_text.empty() &&
        i.default_text.find(' ') == std::string::npos &&
        i.default_text.find('\'') == std::string::npos)
      return "`" + i.default_text + "`";
    return i.default_text;
  };
  const bool output = group == SettingGroup::Output;
  std::string md = output ? "| key | type | unit | default | range | dialects | meaning |\n"
                            "|---|---|---|---|---|---|---|\n"
                          : "| key | type | unit | default | range | meaning |\n"
                            "|---|---|---|---|---|---|\n";
  for (const SettingInfo& i : table().infos) {
    if (i.group != group) continue;
    md += "| `" + i.key + "` | " + std::string(to_string(i.type)) + " | " + i.unit + " | " +
          default_text(i) + " | " + range_text(i) + " | ";
    if (output) {
      std::vector<std::string> names;
      for (GcodeDialect d : i.dialects) names.emplace_back(to_string(d));
      md += (i.dialects.empty() ? std::string("all") : join(names, ", ")) + " | ";
    }
    md += i.doc + " |\n";
  }
  return md;
}

RegionSettings region_settings_for(const ProcessSettings& p, const GcodeOptions& gcode,
                                   const std::string& source) {
  RegionSettings r;
  r.bead_width_mm = p.bead_width_mm;
  r.perimeters = p.perimeters;
  r.outer_perimeter_first = p.outer_perimeter_first;
  r.infill_density = p.infill_density;
  r.infill_angle_deg = p.infill_angle_deg;
  r.infill_pattern = p.infill_pattern == InfillPattern::Grid ? vgrade::InfillPattern::Grid
                                                             : vgrade::InfillPattern::Lines;
  r.alternate_angle = p.alternate_angle;
  r.zigzag = p.zigzag;
  r.top_solid_layers = p.top_solid_layers;
  r.bottom_solid_layers = p.bottom_solid_layers;
  r.outer_perimeter_speed_mm_s = p.speeds.outer_perimeter_mm_s;
  r.perimeter_speed_mm_s = p.speeds.perimeter_mm_s;
  r.infill_speed_mm_s = p.speeds.infill_mm_s;
  r.skin_speed_mm_s = p.speeds.skin_mm_s;
  r.first_layer_speed_mm_s = p.speeds.first_layer_mm_s;
  r.travel_speed_mm_s = gcode.travel_speed_mm_s > 0 ? gcode.travel_speed_mm_s : r.travel_speed_mm_s;
  r.skeleton = p.skeleton;
  r.min_feature_width_mm =
      p.min_feature_width_mm.value_or(std::min(r.min_feature_width_mm, 0.3 * r.bead_width_mm));
  r.min_path_length_mm = p.min_path_length_mm;
  r.min_area_mm2 = p.min_area_mm2;
  r.simplify_tolerance_mm = p.simplify_tolerance_mm;
  r.validate(source + ": process");
  return r;
}

RegionSettings region_settings_for(const Job& job) {
  return region_settings_for(job.process, job.output.gcode, job.source.string());
}

}  // namespace vgrade::io
