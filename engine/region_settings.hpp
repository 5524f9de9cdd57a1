#pragma once
/// \file region_settings.hpp
/// Path-shaping settings of one region (the build's own settings, or a settings part's).
/// All lengths are millimetres, speeds mm/s, angles degrees in the slicing frame's XY plane.

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/error.hpp"

namespace vgrade {

/// Sparse infill pattern.
enum class InfillPattern : std::uint8_t {
  Lines,  ///< parallel raster lines, one direction per layer
  Grid,   ///< two perpendicular directions every layer (each at half the line density)
};

/// Stable lower-case name ("lines", "grid").
inline std::string_view to_string(InfillPattern pattern) {
  return pattern == InfillPattern::Grid ? "grid" : "lines";
}

/// How one region is turned into toolpaths. The in-class defaults are the engine's own (used by
/// engine tests and benchmarks); jobs and `vgrade slice` start from the job file's defaults
/// (io/settings_table.hpp, mapped by io::region_settings_for).
struct RegionSettings {
  double bead_width_mm = 0.45;        ///< nominal extrusion width, also the perimeter pitch
  int perimeters = 2;                 ///< closed loops along every contour and hole
  double infill_density = 0.2;        ///< sparse infill fill ratio in [0, 1]; 0 = no infill
  double infill_angle_deg = 45.0;     ///< raster direction of layer 0, from +X counter-clockwise
  InfillPattern infill_pattern = InfillPattern::Lines;
  bool alternate_angle = true;        ///< add 90° to the raster angle on every odd layer
  int top_solid_layers = 3;           ///< solid skin layers under a top surface
  int bottom_solid_layers = 3;        ///< solid skin layers over a bottom surface
  bool zigzag = true;                 ///< connect neighbouring raster lines along the boundary
  bool outer_perimeter_first = false; ///< print the outer loop before the insets (else after)

  double outer_perimeter_speed_mm_s = 40.0;  ///< the outermost loop of every contour and hole
  double perimeter_speed_mm_s = 40.0;  ///< insets, settings-region loops and thin-wall beads
  double infill_speed_mm_s = 60.0;     ///< sparse infill
  double skin_speed_mm_s = 40.0;       ///< solid top/bottom skin
  double travel_speed_mm_s = 150.0;    ///< non-depositing moves
  /// Every deposition kind's speed on layer 0 when > 0 (travel keeps its own); 0 = off.
  double first_layer_speed_mm_s = 0.0;

  bool skeleton = true;                ///< thin walls become open medial-axis beads
  double min_feature_width_mm = 0.15;  ///< thin parts narrower than this are not printed
  double min_path_length_mm = 0.1;     ///< shorter deposition paths are dropped
  double min_area_mm2 = 0.005;         ///< smaller islands, thin regions and skins are dropped
  /// Outline vertices closer than this to the simplified outline are removed before planning
  /// (Douglas-Peucker); 0 keeps every slice vertex. Dense slices offset several times faster.
  double simplify_tolerance_mm = 0.01;

  /// Throws InputError(source, "<field>", ...) for the first bad value.
  void validate(const std::string& source = "region settings") const {
    auto fail = [&](const char* field, const std::string& message) {
      throw InputError(source, field, message);
    };
    auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (!finite_positive(bead_width_mm)) fail("bead_width_mm", "must be a positive number");
    if (perimeters < 0 || perimeters > 100) fail("perimeters", "must be in [0, 100]");
    if (!std::isfinite(infill_density) || infill_density < 0.0 || infill_density > 1.0)
      fail("infill_density", "must be in [0, 1]");
    if (!std::isfinite(infill_angle_deg)) fail("infill_angle_deg", "must be a finite number");
    if (top_solid_layers < 0) fail("top_solid_layers", "must not be negative");
    if (bottom_solid_layers < 0) fail("bottom_solid_layers", "must not be negative");
    if (!finite_positive(outer_perimeter_speed_mm_s))
      fail("outer_perimeter_speed_mm_s", "must be positive");
    if (!finite_positive(perimeter_speed_mm_s)) fail("perimeter_speed_mm_s", "must be positive");
    if (!finite_positive(infill_speed_mm_s)) fail("infill_speed_mm_s", "must be positive");
    if (!finite_positive(skin_speed_mm_s)) fail("skin_speed_mm_s", "must be positive");
    if (!finite_positive(travel_speed_mm_s)) fail("travel_speed_mm_s", "must be positive");
    if (!std::isfinite(first_layer_speed_mm_s) || first_layer_speed_mm_s < 0.0)
      fail("first_layer_speed_mm_s", "must not be negative");
    if (!std::isfinite(min_feature_width_mm) || min_feature_width_mm < 0.0 ||
        min_feature_width_mm >= bead_width_mm)
      fail("min_feature_width_mm", "must be in [0, bead_width_mm)");
    if (!std::isfinite(min_path_length_mm) || min_path_length_mm < 0.0)
      fail("min_path_length_mm", "must not be negative");
    if (!std::isfinite(min_area_mm2) || min_area_mm2 < 0.0)
      fail("min_area_mm2", "must not be negative");
    if (!std::isfinite(simplify_tolerance_mm) || simplify_tolerance_mm < 0.0 ||
        simplify_tolerance_mm >= 0.5 * bead_width_mm)
      fail("simplify_tolerance_mm", "must be in [0, bead_width_mm / 2)");
  }
};

}  // namespace vgrade
