#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "engine/perimeters.hpp"
#include "engine/skeleton.hpp"

#include "test_support.hpp"

using namespace vgrade;

namespace {

using test::rect;
using test::reversed;

// Deposited area of beads: length × width per segment.
double bead_area(const std::vector<SkeletonBead>& beads) {
  double a = 0.0;
  for (const SkeletonBead& b : beads) {
    const std::size_t n = b.points.size();
    const std::size_t segs = b.closed ? n : n - 1;
    for (std::size_t i = 0; i < segs; ++i) {
      const std::size_t j = (i + 1) % n;
      a += length(b.points[j] - b.points[i]) * 0.5 * (b.width_mm[i] + b.width_mm[j]);
    }
  }
  return a;
}

}  // namespace

TEST_CASE("medial axis of a thin rectangle is its centre segment", "[engine][skeleton]") {
  const ExPolygon wall{rect(0, 0, 50, 1.0), {}};
  const auto axis = medial_axis(wall);
  REQUIRE(axis.size() == 1);
  CHECK_FALSE(axis[0].closed);
  CHECK(polyline_length(axis[0].points) == Approx(50.0 - 1.0).margin(1e-6));
  for (std::size_t i = 0; i < axis[0].points.size(); ++i) {
    CHECK(axis[0].points[i].y == Approx(0.5).margin(1e-6));
    CHECK(axis[0].width_mm[i] == Approx(1.0).margin(1e-6));
  }
}

TEST_CASE("a double-bead wall gives exactly two open beads at plus/minus half a bead",
          "[engine][skeleton]") {
  const double w = 0.45;
  const ExPolygon wall{rect(-87.5, -w, 87.5, w), {}};
  SkeletonOptions opt;
  opt.bead_width_mm = w;
  const auto beads = make_skeleton_beads({wall}, opt);
  REQUIRE(beads.size() == 2);
  std::vector<double> ys;
  for (const SkeletonBead& b : beads) {
    CHECK_FALSE(b.closed);
    // The axis is 175 - 2w/2·2 long; each end extends to half a bead from the end face.
    CHECK(polyline_length(b.points) == Approx(175.0 - w).margin(1e-5));
    for (std::size_t i = 0; i < b.points.size(); ++i) {
      CHECK(b.points[i].y == Approx(b.points[0].y).margin(1e-6));
      CHECK(b.width_mm[i] == Approx(w).margin(1e-6));
      CHECK(std::fabs(b.points[i].x) <= 87.5 - w / 2 + 1e-6);
    }
    ys.push_back(b.points[0].y);
  }
  std::sort(ys.begin(), ys.end());
  CHECK(ys[0] == Approx(-w / 2).margin(1e-6));
  CHECK(ys[1] == Approx(w / 2).margin(1e-6));
}

TEST_CASE("a one-bead wall gives one centre bead", "[engine][skeleton]") {
  const double w = 0.45;
  const ExPolygon wall{rect(0, 10, 175, 10 + w), {}};
  const auto beads = make_skeleton_beads({wall}, {w, 0.15, 4, 0.1});
  REQUIRE(beads.size() == 1);
  CHECK(polyline_length(beads[0].points) == Approx(175.0 - w).margin(1e-5));
  for (const Vec2& p : beads[0].points) CHECK(p.y == Approx(10 + w / 2).margin(1e-6));
  // Narrower than the minimum feature: nothing.
  const ExPolygon hair{rect(0, 0, 20, 0.1), {}};
  CHECK(make_skeleton_beads({hair}, {w, 0.15, 4, 0.1}).empty());
}

TEST_CASE("thin-wall box cross-section: closed beads that fill the 1.2 mm ring",
          "[engine][skeleton]") {
  // box_thinwall_40x40x30_w1.2.stl above its floor: a 40 mm square ring, 1.2 mm walls.
  const double w = 0.45;
  const ExPolygon ring{rect(0, 0, 40, 40), {reversed(rect(1.2, 1.2, 38.8, 38.8))}};
  const Perimeters p = make_perimeters({ring}, {w, 2, true, 0.005});
  CHECK(p.loops.empty());
  REQUIRE(area(p.thin_area) == Approx(area(ring)).epsilon(1e-6));
  const auto beads = make_skeleton_beads(p.thin_area, {w, 0.15, 4, 0.1});
  // round(1.2 / 0.45) = 3 beads of 0.4 mm at 0.2, 0.6 and 1.0 mm from the outside.
  REQUIRE(beads.size() == 3);
  std::vector<double> lengths;
  for (const SkeletonBead& b : beads) {
    CHECK(b.closed);
    // Straight runs are exactly 0.4 wide; the axis bulges towards the outer corners.
    CHECK(*std::min_element(b.width_mm.begin(), b.width_mm.end()) == Approx(0.4).margin(1e-6));
    for (double bw : b.width_mm) CHECK(bw <= 0.4 * std::sqrt(2.0) + 1e-6);
    lengths.push_back(polyline_length(b.points, true));
  }
  std::sort(lengths.begin(), lengths.end());
  // Outer and middle beads turn sharp corners along the corner spokes; the inner bead arcs
  // around the hole's corners at its 0.2 mm distance.
  CHECK(lengths[0] == Approx(4 * 37.6 + 2 * M_PI * 0.2).epsilon(0.002));
  CHECK(lengths[1] == Approx(4 * 38.8).epsilon(0.002));
  CHECK(lengths[2] == Approx(4 * 39.6).epsilon(0.001));
  CHECK(bead_area(beads) == Approx(area(ring)).epsilon(0.005));
}

TEST_CASE("two hollow squares cross-section: two closed beads per square",
          "[engine][skeleton]") {
  // thinwall_two_hollow_squares.obj at z = 0: 10.667 mm squares with 1.047 mm walls.
  const double w = 0.45;
  ExPolygons squares;
  for (double x0 : {65.666687, 123.666718}) {
    const double x1 = x0 + 10.666626, y0 = 94.666672, y1 = 105.333328, t = 1.046661;
    squares.push_back({rect(x0, y0, x1, y1), {reversed(rect(x0 + t, y0 + t, x1 - t, y1 - t))}});
  }
  const Perimeters p = make_perimeters(squares, {w, 2, true, 0.005});
  CHECK(p.loops.empty());
  const auto beads = make_skeleton_beads(p.thin_area, {w, 0.15, 4, 0.1});
  REQUIRE(beads.size() == 4);
  for (const SkeletonBead& b : beads) {
    CHECK(b.closed);
    CHECK(*std::min_element(b.width_mm.begin(), b.width_mm.end()) == Approx(1.046661 / 2).margin(1e-4));
  }
  CHECK(bead_area(beads) == Approx(area(squares)).epsilon(0.015));
}

TEST_CASE("skeleton beads stay inside an L-shaped thin wall", "[engine][skeleton]") {
  const double w = 0.45;
  const ExPolygon ell{{{0, 0}, {30, 0}, {30, 0.9}, {0.9, 0.9}, {0.9, 20}, {0, 20}}, {}};
  const auto beads = make_skeleton_beads({ell}, {w, 0.15, 4, 0.1});
  REQUIRE(beads.size() >= 2);
  double total = 0.0;
  for (const SkeletonBead& b : beads) {
    for (const Vec2& v : b.points) {
      CHECK(v.x >= -1e-9);
      CHECK(v.y >= -1e-9);
      CHECK((v.x <= 0.9 + 1e-9 || v.y <= 0.9 + 1e-9));
    }
    total += polyline_length(b.points, b.closed);
  }
  // Two beads along each leg, roughly the legs' lengths.
  CHECK(total == Approx(2 * (30 + 20)).epsilon(0.05));
}
