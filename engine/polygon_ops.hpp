#pragma once
/// \file polygon_ops.hpp
/// A thin adapter over Clipper 6.4 (ClipperLib): conversions between vgrade's millimetre
/// polygons and Clipper's integer paths, and the boolean and offset operations built on them.
///
/// Scale: one Clipper unit is 1e-5 mm (kClipperUnitsPerMm = 1e5), so coordinates are rounded to
/// 10 nm; the 64-bit range covers ±4.6e13 mm and Clipper's fast 64-bit arithmetic path covers
/// ±10.7 m. Every function here is pure and thread-safe (each call owns its Clipper object).
///
/// Orientation: results always have counter-clockwise (positive-area) contours and clockwise
/// holes in the usual y-up frame; each hole sits inside its ExPolygon's contour. Islands inside
/// holes are separate ExPolygons. Output order is a deterministic function of the input.

#include <cstdint>
#include <span>
#include <vector>

#include <polyclipping/clipper.hpp>

#include "core/geometry.hpp"

namespace vgrade {

/// Clipper integer units per millimetre.
inline constexpr double kClipperUnitsPerMm = 1e5;

/// How overlapping or self-intersecting rings are filled (winding-number rules).
enum class FillRule : std::uint8_t {
  EvenOdd,   ///< inside where the winding number is odd
  NonZero,   ///< inside where the winding number is not zero (orientation-tolerant)
  Positive,  ///< inside where the winding number is > 0 (CCW adds, CW subtracts)
  Negative,  ///< inside where the winding number is < 0
};

/// Corner style for offsets.
enum class JoinStyle : std::uint8_t { Square, Round, Miter };

// ---- conversions -------------------------------------------------------------------------

/// mm → Clipper units (rounded to nearest).
ClipperLib::IntPoint to_clipper(Vec2 p_mm);
/// Clipper units → mm.
Vec2 from_clipper(const ClipperLib::IntPoint& p);
/// A ring or polyline in mm → a Clipper path (orientation kept, consecutive duplicates after
/// rounding removed).
ClipperLib::Path to_clipper(std::span<const Vec2> points_mm);
/// A polygon with holes → paths with the contour forced CCW and holes forced CW.
ClipperLib::Paths to_clipper(const ExPolygon& poly);
ClipperLib::Paths to_clipper(const ExPolygons& polys);
/// A Clipper path → a ring or polyline in mm.
Polygon from_clipper(const ClipperLib::Path& path);
/// Nests a Clipper PolyTree's closed paths into ExPolygons (outer + its direct hole children;
/// islands in holes become further ExPolygons), depth first in tree order.
ExPolygons expolygons_from_polytree(const ClipperLib::PolyTree& tree);

// ---- booleans ----------------------------------------------------------------------------

/// Resolves arbitrary rings (any orientation, overlapping, self-intersecting) under `rule`
/// into disjoint polygons with holes. This is how sliced loops become cross-sections.
ExPolygons union_rings(std::span<const Polygon> rings, FillRule rule = FillRule::NonZero);
/// Union of polygons with holes (merges overlaps).
ExPolygons union_ex(const ExPolygons& polys);
/// subject − clip.
ExPolygons difference_ex(const ExPolygons& subject, const ExPolygons& clip);
/// subject ∩ clip.
ExPolygons intersection_ex(const ExPolygons& subject, const ExPolygons& clip);
/// Parts of open polylines inside `clip` (boundary points count as inside, Clipper's rule).
std::vector<Polyline> clip_polylines_inside(std::span<const Polyline> lines,
                                            const ExPolygons& clip);
/// Parts of open polylines outside `clip`.
std::vector<Polyline> clip_polylines_outside(std::span<const Polyline> lines,
                                             const ExPolygons& clip);

// ---- offsets -----------------------------------------------------------------------------

/// Options for offset_ex.
struct OffsetOptions {
  JoinStyle join = JoinStyle::Miter;
  double miter_limit = 3.0;          ///< multiples of |delta| (Clipper's MiterLimit)
  double arc_tolerance_mm = 0.005;   ///< max deviation of round joins from the true arc, mm
};

/// Grows (delta_mm > 0) or shrinks (delta_mm < 0) polygons with holes; holes shrink when the
/// contour grows. Parts that vanish are dropped.
ExPolygons offset_ex(const ExPolygons& polys, double delta_mm, const OffsetOptions& options = {});

/// The area within `delta_mm` (> 0) of open polylines: each swept by a disc of that radius
/// with butt ends (a bead of width 2·delta along its centre line), unioned.
ExPolygons offset_polylines(std::span<const Polyline> lines, double delta_mm,
                            const OffsetOptions& options = {});

/// Number of contours and holes over all polygons.
struct RingCounts {
  std::size_t contours = 0;
  std::size_t holes = 0;
};
RingCounts count_rings(const ExPolygons& polys);

}  // namespace vgrade
