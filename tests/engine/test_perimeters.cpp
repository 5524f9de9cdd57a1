#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "engine/perimeters.hpp"

#include "test_support.hpp"

using namespace vgrade;

namespace {

using test::rect;
using test::reversed;

double segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return length(p - (a + ab * t));
}

double boundary_distance(const ExPolygon& poly, Vec2 p) {
  double d = 1e300;
  auto ring = [&](const Polygon& r) {
    for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
      d = std::min(d, segment_distance(p, r[j], r[i]));
  };
  ring(poly.contour);
  for (const Polygon& h : poly.holes) ring(h);
  return d;
}

bool inside(const ExPolygon& poly, Vec2 p) {
  bool in = false;
  auto ring = [&](const Polygon& r) {
    for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
      if ((r[i].y > p.y) != (r[j].y > p.y) &&
          p.x < r[j].x + (p.y - r[j].y) * (r[i].x - r[j].x) / (r[i].y - r[j].y))
        in = !in;
  };
  ring(poly.contour);
  for (const Polygon& h : poly.holes) ring(h);
  return in;
}

}  // namespace

TEST_CASE("perimeters of a 20 mm square have exact loop lengths", "[engine][perimeters]") {
  const double w = 0.45;
  const ExPolygon square{rect(0, 0, 20, 20), {}};
  PerimeterOptions opt;
  opt.bead_width_mm = w;
  opt.perimeters = 3;
  const Perimeters p = make_perimeters({square}, opt);
  REQUIRE(p.loops.size() == 3);
  for (int level = 0; level < 3; ++level) {
    const PerimeterLoop& loop = p.loops[static_cast<std::size_t>(level)];
    CHECK(loop.level == level);
    CHECK_FALSE(loop.hole);
    CHECK(signed_area(loop.ring) > 0.0);
    CHECK(ring_length(loop.ring) == Approx(4.0 * (20.0 - (2 * level + 1) * w)).margin(1e-4));
    for (const Vec2& v : loop.ring) {
      CHECK(inside(square, v));
      CHECK(boundary_distance(square, v) == Approx((level + 0.5) * w).margin(1e-4));
    }
  }
  CHECK(p.thin_area.empty());
  CHECK(area(p.infill_area) == Approx(std::pow(20.0 - 6 * w, 2)).epsilon(1e-6));
}

TEST_CASE("holes get clockwise loops around them", "[engine][perimeters]") {
  const double w = 0.5;
  const ExPolygon frame{rect(0, 0, 30, 30), {reversed(rect(10, 10, 20, 20))}};
  const Perimeters p = make_perimeters({frame}, {w, 2, true, 0.005});
  int holes = 0;
  for (const PerimeterLoop& loop : p.loops) {
    if (!loop.hole) continue;
    ++holes;
    CHECK(signed_area(loop.ring) < 0.0);
    CHECK(ring_length(loop.ring) == Approx(4.0 * (10.0 + (2 * loop.level + 1) * w)).margin(1e-4));
    for (const Vec2& v : loop.ring) {
      CHECK(inside(frame, v));
      CHECK(boundary_distance(frame, v) >= (loop.level + 0.5) * w - 1e-4);
    }
  }
  CHECK(holes == 2);
  CHECK(area(p.infill_area) == Approx(std::pow(30.0 - 4 * w, 2) - std::pow(10.0 + 4 * w, 2)));
}

TEST_CASE("no perimeter point leaves the outline or comes within half a bead of it",
          "[engine][perimeters]") {
  // An L-shape with a notch and a slanted edge: reflex and acute corners.
  const ExPolygon shape{{{0, 0}, {25, 0}, {25, 6}, {9, 6}, {14, 18}, {0, 18}}, {}};
  const double w = 0.45;
  const Perimeters p = make_perimeters({shape}, {w, 3, true, 0.005});
  REQUIRE(p.loops.size() >= 3);
  for (const PerimeterLoop& loop : p.loops) {
    for (std::size_t i = 0; i < loop.ring.size(); ++i) {
      const Vec2 a = loop.ring[i];
      const Vec2 b = loop.ring[(i + 1) % loop.ring.size()];
      for (double t : {0.0, 0.25, 0.5, 0.75}) {
        const Vec2 q = a + (b - a) * t;
        CHECK(inside(shape, q));
        CHECK(boundary_distance(shape, q) >= w / 2 - 1e-4);
      }
    }
  }
  // The infill area keeps half a bead from the last loop.
  for (const ExPolygon& f : p.infill_area)
    for (const Vec2& v : f.contour) CHECK(boundary_distance(shape, v) >= 3 * w - 1e-3);
}

TEST_CASE("a region thinner than the perimeter depth goes to the thin area",
          "[engine][perimeters]") {
  const ExPolygon wall{rect(-87.5, -0.45, 87.5, 0.45), {}};
  const Perimeters p = make_perimeters({wall}, {0.45, 2, true, 0.005});
  CHECK(p.loops.empty());
  CHECK(p.infill_area.empty());
  CHECK(area(p.thin_area) == Approx(175.0 * 0.9).epsilon(1e-6));

  PerimeterOptions no_split{0.45, 2, false, 0.005};
  const Perimeters collapsed = make_perimeters({wall}, no_split);
  CHECK(collapsed.thin_area.empty());
  CHECK(collapsed.loops.size() == 1);  // the collapsed loop a plain offset would print

  // A square with a thin fin: the square keeps its loops, the fin becomes thin area.
  const ExPolygon finned{{{0, 0}, {10, 0}, {10, 4.8}, {20, 4.8}, {20, 5.2}, {10, 5.2}, {10, 10},
                          {0, 10}},
                         {}};
  const Perimeters f = make_perimeters({finned}, {0.4, 2, true, 0.005});
  CHECK(f.loops.size() == 2);
  CHECK(area(f.thin_area) == Approx(10.0 * 0.4).epsilon(1e-3));
}
