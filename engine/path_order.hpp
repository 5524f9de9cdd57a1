#pragma once
/// \file path_order.hpp
/// Print order within a group of paths: greedy nearest neighbour from the current position.
/// Closed loops start at their vertex nearest the current position; open polylines may be
/// reversed. Ties go to the lower index (then the unreversed direction), so the order is a
/// deterministic function of the input.

#include <vector>

#include "core/geometry.hpp"

namespace vgrade {

/// A path to be ordered. `width_mm` is optional per-point data that follows the points when
/// they are rotated or reversed (empty = none).
struct OrderablePath {
  Polyline points;            ///< closed loops: first point not repeated
  std::vector<double> width_mm;
  bool closed = false;
};

/// Returns `paths` in print order, each rotated (closed) or possibly reversed (open) so it
/// starts where it should. `position` is the start position on entry and the end of the last
/// path on return (a closed loop ends where it starts).
std::vector<OrderablePath> order_nearest_neighbour(std::vector<OrderablePath> paths,
                                                   Vec2& position);

}  // namespace vgrade
