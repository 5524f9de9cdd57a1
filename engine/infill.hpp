#pragma once
/// \file infill.hpp
/// Raster infill: parallel lines at a fixed spacing and angle clipped exactly to an area by a
/// scanline, optionally joined into zig-zags along the area's boundary; and what covers each
/// layer from its neighbours' cross-sections, for top/bottom skins. Millimetres, degrees from +X (CCW).

#include <optional>
#include <span>
#include <vector>

#include "core/geometry.hpp"
#include "core/parallel.hpp"

namespace vgrade {

/// Options for fill_lines.
struct LineFillOptions {
  double spacing_mm = 2.25;       ///< centre-to-centre distance between raster lines (> 0)
  double angle_deg = 45.0;        ///< raster direction from +X, counter-clockwise
  bool zigzag = true;             ///< connect neighbouring lines along the boundary
  double max_connection_mm = 0.0; ///< longest boundary connector; 0 = 3 × spacing
  double min_length_mm = 0.0;     ///< shorter resulting polylines are dropped
};

/// Raster lines inside `area`. Lines sit at (k + 1/2) · spacing from the origin across the
/// raster direction (k integer), so they line up from layer to layer. Deterministic order:
/// across the raster direction, then along it.
std::vector<Polyline> fill_lines(const ExPolygons& area, const LineFillOptions& options);

/// Line spacing for a fill ratio: bead / density for one direction, 2 · bead / density for each
/// of the two grid directions. Density must be in (0, 1].
double infill_spacing_mm(double bead_width_mm, double density, bool grid);

/// What covers layer i on both sides: the intersection of the cross-sections of the `above`
/// layers over it and the `below` layers under it, for every layer of a stack at once. The skin
/// of an infill area on layer i is then `difference_ex(infill_area, *cover[i])`: the part not
/// covered by every one of those neighbours (top and bottom skin). A layer whose window runs
/// past the top or bottom of the stack gets nullopt: the surface is exposed there and all of
/// its infill is skin. Windows are answered from a doubling table
/// of intersections (each level intersects pairs of the level below, and a window of w layers
/// is two overlapping entries), so a layer costs about three intersections however many
/// islands it has, instead of above + below per island. Requires above + below > 0.
std::vector<std::optional<ExPolygons>> solid_covers(std::span<const ExPolygons* const> layers,
                                                    int above, int below,
                                                    ExecutionPolicy policy = ExecutionPolicy::Par);

}  // namespace vgrade
