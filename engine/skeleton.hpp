#pragma once
/// \file skeleton.hpp
/// Thin walls: the medial axis of regions too narrow for closed perimeters, and open (or, around
/// a thin ring, closed) bead polylines parallel to it.
///
/// A branch of local width W gets n = clamp(round(W / bead), 1, max_beads) beads of width W / n,
/// centred at -W/2 + (k + 1/2) W / n from the axis. So a wall two beads thick gives two open
/// polylines at ±bead/2 from its centre line, a wall one bead thick one centre polyline. Free
/// axis ends are extended so every bead ends half its width short of the end face.
/// Millimetres in the layer's plane.

#include <vector>

#include "core/geometry.hpp"

namespace vgrade {

/// Options for medial_axis and make_skeleton_beads.
struct SkeletonOptions {
  double bead_width_mm = 0.45;   ///< nominal bead width; sets the bead count
  double min_width_mm = 0.15;    ///< axis parts where the region is narrower are dropped
  int max_beads = 4;             ///< upper bound on the bead count of one branch
  double min_length_mm = 0.1;    ///< shorter beads are dropped
};

/// A medial-axis branch: points with the region's full local width at each.
struct AxisBranch {
  Polyline points;
  std::vector<double> width_mm;  ///< full width of the region at each point (2 × radius)
  bool closed = false;           ///< a cycle (first point not repeated)
};

/// Medial axis of one polygon with holes (Boost.Polygon segment Voronoi diagram). Spokes to
/// convex corners are removed, free ends are not extended. Deterministic.
std::vector<AxisBranch> medial_axis(const ExPolygon& region, const SkeletonOptions& options = {});

/// One thin-wall bead.
struct SkeletonBead {
  Polyline points;
  std::vector<double> width_mm;  ///< bead width at each point
  bool closed = false;
};

/// Beads filling `thin` (regions narrower than a few beads), in a deterministic order.
std::vector<SkeletonBead> make_skeleton_beads(const ExPolygons& thin,
                                              const SkeletonOptions& options = {});

/// Length of an open (or, when `closed`, closed) polyline in mm.
double polyline_length(const Polyline& points, bool closed = false);

}  // namespace vgrade
