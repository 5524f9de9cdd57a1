// Clipper adapter: conversions, booleans, offsets and open-path clipping against exact areas.
#include <catch2/catch.hpp>

#include <cmath>

#include "engine/polygon_ops.hpp"

using namespace vgrade;

namespace {

Polygon square(double x0, double y0, double side) {
  return {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
}

Polygon reversed(Polygon p) {
  std::reverse(p.begin(), p.end());
  return p;
}

double total_length(const std::vector<Polyline>& lines) {
  double sum = 0.0;
  for (const Polyline& l : lines)
    for (std::size_t i = 1; i < l.size(); ++i) sum += length(l[i] - l[i - 1]);
  return sum;
}

}  // namespace

TEST_CASE("points round-trip through Clipper units at 1e-5 mm", "[engine][polygon_ops]") {
  const Vec2 p{123.456789, -0.000004};
  const Vec2 q = from_clipper(to_clipper(p));
  CHECK(std::fabs(q.x - p.x) <= 0.5e-5);
  CHECK(std::fabs(q.y - p.y) <= 0.5e-5);
  CHECK(to_clipper(Vec2{1.0, -2.0}).X == 100000);
  CHECK(to_clipper(Vec2{1.0, -2.0}).Y == -200000);
  // Rounded duplicates are dropped from paths.
  const Polygon ring{{0, 0}, {0.000001, 0}, {1, 0}, {1, 1}};
  CHECK(to_clipper(ring).size() == 3);
}

TEST_CASE("union_rings nests a CW hole inside a CCW contour", "[engine][polygon_ops]") {
  const std::vector<Polygon> rings{square(0, 0, 10), reversed(square(3, 3, 4))};
  const ExPolygons out = union_rings(rings, FillRule::NonZero);
  REQUIRE(out.size() == 1);
  REQUIRE(out[0].holes.size() == 1);
  CHECK(signed_area(out[0].contour) == Approx(100.0));
  CHECK(signed_area(out[0].holes[0]) == Approx(-16.0));
  CHECK(area(out) == Approx(84.0));
}

TEST_CASE("fill rules differ on nested same-orientation rings", "[engine][polygon_ops]") {
  const std::vector<Polygon> rings{square(0, 0, 10), square(3, 3, 4)};
  CHECK(area(union_rings(rings, FillRule::NonZero)) == Approx(100.0));
  CHECK(area(union_rings(rings, FillRule::EvenOdd)) == Approx(84.0));
  // Clockwise input: Positive keeps nothing, Negative and NonZero keep it (as CCW output).
  const std::vector<Polygon> cw{reversed(square(0, 0, 2))};
  CHECK(union_rings(cw, FillRule::Positive).empty());
  const ExPolygons neg = union_rings(cw, FillRule::Negative);
  REQUIRE(neg.size() == 1);
  CHECK(signed_area(neg[0].contour) == Approx(4.0));
}

TEST_CASE("an island inside a hole becomes its own ExPolygon", "[engine][polygon_ops]") {
  const std::vector<Polygon> rings{square(0, 0, 10), reversed(square(2, 2, 6)), square(4, 4, 2)};
  const ExPolygons out = union_rings(rings, FillRule::NonZero);
  REQUIRE(out.size() == 2);
  const RingCounts counts = count_rings(out);
  CHECK(counts.contours == 2);
  CHECK(counts.holes == 1);
  CHECK(area(out) == Approx(100.0 - 36.0 + 4.0));
}

TEST_CASE("union, difference and intersection of overlapping squares", "[engine][polygon_ops]") {
  const ExPolygons a{{square(0, 0, 10), {}}};
  const ExPolygons b{{square(5, 5, 10), {}}};
  ExPolygons both = a;
  both.push_back(b[0]);
  CHECK(area(union_ex(both)) == Approx(175.0));
  CHECK(union_ex(both).size() == 1);
  CHECK(area(difference_ex(a, b)) == Approx(75.0));
  CHECK(area(intersection_ex(a, b)) == Approx(25.0));
  // Orientation of input does not matter: contours are forced CCW, holes CW.
  const ExPolygons a_cw{{reversed(square(0, 0, 10)), {}}};
  CHECK(area(intersection_ex(a_cw, b)) == Approx(25.0));
  // A polygon with a hole minus a square overlapping the hole.
  const ExPolygons ring{{square(0, 0, 10), {square(2, 2, 6)}}};
  CHECK(area(difference_ex(ring, ExPolygons{{square(-1, -1, 3), {}}})) ==
        Approx(64.0 - 4.0));
}

TEST_CASE("offsets of a square match exact areas", "[engine][polygon_ops]") {
  const ExPolygons sq{{square(0, 0, 10), {}}};
  CHECK(area(offset_ex(sq, 1.0)) == Approx(144.0).epsilon(1e-9));      // miter keeps corners
  CHECK(area(offset_ex(sq, -1.0)) == Approx(64.0).epsilon(1e-9));
  OffsetOptions round;
  round.join = JoinStyle::Round;
  round.arc_tolerance_mm = 0.0005;
  // 100 + perimeter·1 + π·1²; the polygonal arcs lose at most a little area.
  CHECK(area(offset_ex(sq, 1.0, round)) == Approx(140.0 + M_PI).epsilon(1e-3));
  CHECK(offset_ex(sq, -5.01).empty());
  // Growing a ring shrinks its hole.
  const ExPolygons ring{{square(0, 0, 10), {square(3, 3, 4)}}};
  const ExPolygons grown = offset_ex(ring, 1.0);
  REQUIRE(grown.size() == 1);
  REQUIRE(grown[0].holes.size() == 1);
  CHECK(std::fabs(signed_area(grown[0].holes[0])) == Approx(4.0).epsilon(1e-9));
  CHECK(signed_area(grown[0].holes[0]) < 0.0);
}

TEST_CASE("open polylines are split at the clip boundary", "[engine][polygon_ops]") {
  const ExPolygons clip{{square(0, 0, 10), {square(4, 4, 2)}}};
  const std::vector<Polyline> lines{{{-5, 5}, {15, 5}}};
  const auto inside = clip_polylines_inside(lines, clip);
  const auto outside = clip_polylines_outside(lines, clip);
  CHECK(inside.size() == 2);   // broken by the hole
  CHECK(total_length(inside) == Approx(8.0));
  CHECK(outside.size() == 3);  // before, in the hole, after
  CHECK(total_length(outside) == Approx(12.0));
}
