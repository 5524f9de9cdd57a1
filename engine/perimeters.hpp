#pragma once
/// \file perimeters.hpp
/// Closed perimeter loops of one layer's cross-section by Clipper offsets, the infill area they
/// leave inside, and the thin parts that are too narrow for closed loops (for the skeleton).
///
/// Geometry: loop i (0 = outer) runs at (i + 1/2) bead widths inside the outline, miter-joined,
/// so straight-sided corners stay sharp (no overlap, no gap). Contour loops are counter-clockwise,
/// loops around holes clockwise. All lengths in millimetres, in the layer's plane.

#include <vector>

#include "core/geometry.hpp"

namespace vgrade {

/// Options for make_perimeters.
struct PerimeterOptions {
  double bead_width_mm = 0.45;
  int perimeters = 2;
  /// Split off parts narrower than 2 * max(perimeters, 1) bead widths into `thin_area` instead
  /// of giving them collapsed loops.
  bool split_thin = true;
  double min_area_mm2 = 0.005;  ///< thin parts and infill islands below this are dropped
};

/// One closed loop (first point not repeated).
struct PerimeterLoop {
  Polygon ring;     ///< CCW around a contour, CW around a hole
  int level = 0;    ///< 0 = outer perimeter, 1.. = insets
  bool hole = false;
};

/// Result of make_perimeters.
struct Perimeters {
  std::vector<PerimeterLoop> loops;  ///< by level, then in Clipper's deterministic order
  ExPolygons infill_area;  ///< inside the last loop minus half a bead (infill centre lines go here)
  ExPolygons thin_area;    ///< parts too narrow for closed loops (empty unless split_thin)
};

/// Perimeters of `region` (disjoint polygons with holes).
Perimeters make_perimeters(const ExPolygons& region, const PerimeterOptions& options = {});

/// Length of a closed ring in mm.
double ring_length(const Polygon& ring);

}  // namespace vgrade
