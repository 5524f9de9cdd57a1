#pragma once
/// \file planar_region.hpp
/// A part's exact cross-section on one layer plane, indexed for the two queries grading asks:
/// is a point inside, and where does a segment cross the boundary.
///
/// On planar layers the zero set of a part's signed distance restricted to the layer's plane
/// is the part's cross-section, so a region field without a blend can be evaluated exactly from
/// the polygons the slicer cuts, with no voxels (see PlanarSections in field_set.hpp).
///
/// Method. The boundary's edges are bucketed into bands across the region's longer bounding-box
/// axis (the sweep axis). `contains` counts, within the point's band, the edges a ray along the
/// other axis crosses (half-open rule on the sweep coordinate, so a ray through a vertex counts
/// once); `crossings` tests the edges of the bands a segment spans, keeping each intersection in
/// the band its sweep coordinate falls in, so an edge listed in several bands reports once.
/// Rings are combined even-odd, which for the slicer's output (CCW contours, CW holes, no
/// overlaps) is the region itself.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/geometry.hpp"

namespace vgrade::fields {

class PlanarRegion {
 public:
  PlanarRegion() = default;
  explicit PlanarRegion(const ExPolygons& region);

  bool empty() const { return edges_.empty(); }
  std::size_t edge_count() const { return edges_.size(); }

  /// True inside the region (the boundary itself may go either way, as for any point exactly
  /// on an edge).
  bool contains(Vec2 p) const;

  /// Appends the parameters t in [0, 1] at which the segment a + t·(b − a) crosses or touches
  /// the boundary, unsorted; a crossing through a ring vertex may be reported once per edge,
  /// and one within a relative 1e-9 of a vertex or a segment end is reported rather than
  /// missed.
  void crossings(Vec2 a, Vec2 b, std::vector<double>& t) const;

 private:
  struct Edge {
    Vec2 p, q;
    double x_lo, x_hi, y_lo, y_hi;  ///< bounding box, for a cheap rejection before the test
  };

  double sweep(Vec2 p) const { return sweep_is_x_ ? p.x : p.y; }
  double across(Vec2 p) const { return sweep_is_x_ ? p.y : p.x; }
  std::size_t band_of(double s) const;

  std::vector<Edge> edges_;
  bool sweep_is_x_ = true;
  double lo_ = 0.0;          ///< sweep coordinate where band 0 starts
  double band_width_ = 1.0;
  std::size_t bands_ = 0;
  double min_x_ = 0, min_y_ = 0, max_x_ = 0, max_y_ = 0;  ///< bounding box
  std::vector<std::uint32_t> band_start_;  ///< CSR: band b's edges are band_edges_[start[b], start[b+1])
  std::vector<std::uint32_t> band_edges_;
};

}  // namespace vgrade::fields
