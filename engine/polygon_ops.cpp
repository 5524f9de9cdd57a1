#include "engine/polygon_ops.hpp"

#include <algorithm>
#include <cmath>

namespace vgrade {
namespace {

using ClipperLib::cInt;

ClipperLib::PolyFillType to_fill_type(FillRule rule) {
  switch (rule) {
    case FillRule::EvenOdd: return ClipperLib::pftEvenOdd;
    case FillRule::NonZero: return ClipperLib::pftNonZero;
    case FillRule::Positive: return ClipperLib::pftPositive;
    case FillRule::Negative: return ClipperLib::pftNegative;
  }
  return ClipperLib::pftNonZero;
}

ClipperLib::JoinType to_join_type(JoinStyle join) {
  switch (join) {
    case JoinStyle::Square: return ClipperLib::jtSquare;
    case JoinStyle::Round: return ClipperLib::jtRound;
    case JoinStyle::Miter: return ClipperLib::jtMiter;
  }
  return ClipperLib::jtMiter;
}

void append_node(const ClipperLib::PolyNode& outer, ExPolygons& out) {
  ExPolygon poly;
  poly.contour = from_clipper(outer.Contour);
  // Clipper's outers are positive with ReverseSolution off; enforce it for offset trees too.
  if (signed_area(poly.contour) < 0) std::reverse(poly.contour.begin(), poly.contour.end());
  poly.holes.reserve(outer.Childs.size());
  for (const ClipperLib::PolyNode* hole : outer.Childs) {
    Polygon ring = from_clipper(hole->Contour);
    if (signed_area(ring) > 0) std::reverse(ring.begin(), ring.end());
    poly.holes.push_back(std::move(ring));
  }
  out.push_back(std::move(poly));
  for (const ClipperLib::PolyNode* hole : outer.Childs)
    for (const ClipperLib::PolyNode* island : hole->Childs) append_node(*island, out);
}

ExPolygons run_boolean(ClipperLib::ClipType type, const ClipperLib::Paths& subject,
                       const ClipperLib::Paths& clip, ClipperLib::PolyFillType fill) {
  ClipperLib::Clipper clipper;
  clipper.AddPaths(subject, ClipperLib::ptSubject, true);
  if (!clip.empty()) clipper.AddPaths(clip, ClipperLib::ptClip, true);
  ClipperLib::PolyTree tree;
  clipper.Execute(type, tree, fill, fill);
  return expolygons_from_polytree(tree);
}

std::vector<Polyline> run_open_clip(ClipperLib::ClipType type, std::span<const Polyline> lines,
                                    const ExPolygons& clip) {
  ClipperLib::Clipper clipper;
  for (const Polyline& line : lines) {
    ClipperLib::Path path = to_clipper(line);
    if (path.size() >= 2) clipper.AddPath(path, ClipperLib::ptSubject, false);
  }
  clipper.AddPaths(to_clipper(clip), ClipperLib::ptClip, true);
  ClipperLib::PolyTree tree;
  clipper.Execute(type, tree, ClipperLib::pftNonZero, ClipperLib::pftNonZero);
  ClipperLib::Paths open;
  ClipperLib::OpenPathsFromPolyTree(tree, open);
  std::vector<Polyline> out;
  out.reserve(open.size());
  for (const ClipperLib::Path& p : open) out.push_back(from_clipper(p));
  return out;
}

}  // namespace

ClipperLib::IntPoint to_clipper(Vec2 p) {
  return {static_cast<cInt>(std::llround(p.x * kClipperUnitsPerMm)),
          static_cast<cInt>(std::llround(p.y * kClipperUnitsPerMm))};
}

Vec2 from_clipper(const ClipperLib::IntPoint& p) {
  return {static_cast<double>(p.X) / kClipperUnitsPerMm,
          static_cast<double>(p.Y) / kClipperUnitsPerMm};
}

ClipperLib::Path to_clipper(std::span<const Vec2> points) {
  ClipperLib::Path path;
  path.reserve(points.size());
  for (const Vec2& p : points) {
    const ClipperLib::IntPoint q = to_clipper(p);
    if (path.empty() || path.back() != q) path.push_back(q);
  }
  return path;
}

ClipperLib::Paths to_clipper(const ExPolygon& poly) {
  ClipperLib::Paths paths;
  paths.reserve(1 + poly.holes.size());
  paths.push_back(to_clipper(poly.contour));
  if (!ClipperLib::Orientation(paths.back())) ClipperLib::ReversePath(paths.back());
  for (const Polygon& hole : poly.holes) {
    paths.push_back(to_clipper(hole));
    if (ClipperLib::Orientation(paths.back())) ClipperLib::ReversePath(paths.back());
  }
  return paths;
}

ClipperLib::Paths to_clipper(const ExPolygons& polys) {
  ClipperLib::Paths paths;
  for (const ExPolygon& poly : polys) {
    ClipperLib::Paths p = to_clipper(poly);
    for (ClipperLib::Path& path : p) paths.push_back(std::move(path));
  }
  return paths;
}

Polygon from_clipper(const ClipperLib::Path& path) {
  Polygon ring;
  ring.reserve(path.size());
  for (const ClipperLib::IntPoint& p : path) ring.push_back(from_clipper(p));
  return ring;
}

ExPolygons expolygons_from_polytree(const ClipperLib::PolyTree& tree) {
  ExPolygons out;
  for (const ClipperLib::PolyNode* node : tree.Childs)
    if (!node->IsOpen()) append_node(*node, out);
  return out;
}

ExPolygons union_rings(std::span<const Polygon> rings, FillRule rule) {
  ClipperLib::Paths paths;
  paths.reserve(rings.size());
  for (const Polygon& ring : rings) {
    ClipperLib::Path path = to_clipper(ring);
    if (path.size() >= 3) paths.push_back(std::move(path));
  }
  return run_boolean(ClipperLib::ctUnion, paths, {}, to_fill_type(rule));
}

ExPolygons union_ex(const ExPolygons& polys) {
  return run_boolean(ClipperLib::ctUnion, to_clipper(polys), {}, ClipperLib::pftNonZero);
}

ExPolygons difference_ex(const ExPolygons& subject, const ExPolygons& clip) {
  return run_boolean(ClipperLib::ctDifference, to_clipper(subject), to_clipper(clip),
                     ClipperLib::pftNonZero);
}

ExPolygons intersection_ex(const ExPolygons& subject, const ExPolygons& clip) {
  return run_boolean(ClipperLib::ctIntersection, to_clipper(subject), to_clipper(clip),
                     ClipperLib::pftNonZero);
}

std::vector<Polyline> clip_polylines_inside(std::span<const Polyline> lines,
                                            const ExPolygons& clip) {
  return run_open_clip(ClipperLib::ctIntersection, lines, clip);
}

std::vector<Polyline> clip_polylines_outside(std::span<const Polyline> lines,
                                             const ExPolygons& clip) {
  return run_open_clip(ClipperLib::ctDifference, lines, clip);
}

ExPolygons offset_ex(const ExPolygons& polys, double delta_mm, const OffsetOptions& options) {
  ClipperLib::ClipperOffset offset(options.miter_limit,
                                   options.arc_tolerance_mm * kClipperUnitsPerMm);
  offset.AddPaths(to_clipper(polys), to_join_type(options.join), ClipperLib::etClosedPolygon);
  ClipperLib::PolyTree tree;
  offset.Execute(tree, delta_mm * kClipperUnitsPerMm);
  return expolygons_from_polytree(tree);
}

ExPolygons offset_polylines(std::span<const Polyline> lines, double delta_mm,
                            const OffsetOptions& options) {
  ClipperLib::ClipperOffset offset(options.miter_limit,
                                   options.arc_tolerance_mm * kClipperUnitsPerMm);
  for (const Polyline& line : lines)
    if (line.size() >= 2)
      offset.AddPath(to_clipper(line), to_join_type(options.join), ClipperLib::etOpenButt);
  ClipperLib::PolyTree tree;
  offset.Execute(tree, delta_mm * kClipperUnitsPerMm);
  return expolygons_from_polytree(tree);
}

RingCounts count_rings(const ExPolygons& polys) {
  RingCounts counts;
  counts.contours = polys.size();
  for (const ExPolygon& p : polys) counts.holes += p.holes.size();
  return counts;
}

}  // namespace vgrade
