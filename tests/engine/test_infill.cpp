#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.hpp"
#include "engine/infill.hpp"
#include "engine/polygon_ops.hpp"
#include "engine/skeleton.hpp"

#include "test_support.hpp"

using namespace vgrade;

namespace {

using test::rect;
using test::reversed;

double total_length(const std::vector<Polyline>& lines) {
  double l = 0.0;
  for (const Polyline& p : lines) l += polyline_length(p);
  return l;
}

bool inside(const ExPolygon& poly, Vec2 p, double eps = 1e-7) {
  // Points on the boundary count as inside: test a tiny neighbourhood.
  auto in = [&](Vec2 q) {
    bool r = false;
    auto ring = [&](const Polygon& pts) {
      for (std::size_t i = 0, j = pts.size() - 1; i < pts.size(); j = i++)
        if ((pts[i].y > q.y) != (pts[j].y > q.y) &&
            q.x < pts[j].x + (q.y - pts[j].y) * (pts[i].x - pts[j].x) / (pts[i].y - pts[j].y))
          r = !r;
    };
    ring(poly.contour);
    for (const Polygon& h : poly.holes) ring(h);
    return r;
  };
  for (double dx : {0.0, eps, -eps})
    for (double dy : {0.0, eps, -eps})
      if (in(p + Vec2{dx, dy})) return true;
  return false;
}

/// The reference definition of a layer's skin, one neighbour at a time (what the planner did
/// before solid_covers): the part of `infill_area` not covered by every one of `above` or of
/// `below`; an incomplete side (fewer neighbours than solid layers) makes it all skin.
ExPolygons skin_area(const ExPolygons& infill_area, std::span<const ExPolygons* const> above,
                     bool above_complete, std::span<const ExPolygons* const> below,
                     bool below_complete) {
  if (infill_area.empty()) return {};
  if (!above_complete || !below_complete) return infill_area;
  // Covered where every neighbour on both sides has infill: the rest is a top or bottom skin.
  ExPolygons covered = infill_area;
  for (const ExPolygons* layer : above) {
    covered = intersection_ex(covered, *layer);
    if (covered.empty()) return infill_area;
  }
  for (const ExPolygons* layer : below) {
    covered = intersection_ex(covered, *layer);
    if (covered.empty()) return infill_area;
  }
  return difference_ex(infill_area, covered);
}

}  // namespace

TEST_CASE("axis-aligned raster of a square: exact count, spacing and length", "[engine][infill]") {
  const ExPolygons square{{rect(0, 0, 20, 20), {}}};
  LineFillOptions opt;
  opt.spacing_mm = 1.0;
  opt.angle_deg = 0.0;
  opt.zigzag = false;
  const auto lines = fill_lines(square, opt);
  REQUIRE(lines.size() == 20);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    REQUIRE(lines[k].size() == 2);
    CHECK(lines[k][0].y == Approx(k + 0.5));
    CHECK(lines[k][1].y == Approx(k + 0.5));
    CHECK(polyline_length(lines[k]) == Approx(20.0));
  }
}

TEST_CASE("raster length is area / spacing at any angle, lines one spacing apart",
          "[engine][infill]") {
  const ExPolygons shape{{rect(-13, -7, 27, 21), {reversed(rect(0, 0, 8, 5))}}};
  const double a = area(shape);
  for (double angle : {0.0, 30.0, 45.0, 90.0, 117.0}) {
    LineFillOptions opt;
    opt.spacing_mm = 0.9;
    opt.angle_deg = angle;
    opt.zigzag = false;
    const auto lines = fill_lines(shape, opt);
    // Each line stands for a strip one spacing wide; the boundary costs at most a strip per side.
    CHECK(total_length(lines) == Approx(a / opt.spacing_mm).epsilon(0.03));
    const double t = angle * std::numbers::pi / 180.0;
    const Vec2 across{-std::sin(t), std::cos(t)};
    for (const Polyline& l : lines) {
      const double c = dot(l.front(), across) / opt.spacing_mm - 0.5;
      CHECK(c == Approx(std::round(c)).margin(1e-6));  // on the (k + 1/2) · spacing grid
      CHECK(dot(l.back() - l.front(), across) == Approx(0.0).margin(1e-6));
      for (const Vec2& p : l) CHECK(inside(shape[0], p));
      CHECK(inside(shape[0], 0.5 * (l.front() + l.back())));
    }
  }
}

TEST_CASE("zig-zag joins neighbouring lines along the boundary", "[engine][infill]") {
  const ExPolygons square{{rect(0, 0, 20, 20), {}}};
  LineFillOptions opt;
  opt.spacing_mm = 1.0;
  opt.angle_deg = 0.0;
  opt.zigzag = true;
  const auto lines = fill_lines(square, opt);
  REQUIRE(lines.size() == 1);
  // 20 lines of 20 mm plus 19 connectors of one spacing along the sides.
  CHECK(polyline_length(lines[0]) == Approx(20 * 20.0 + 19 * 1.0));
  for (const Vec2& p : lines[0]) CHECK(inside(square[0], p));

  // With a hole, connectors never cross it and every point stays in the area.
  const ExPolygons frame{{rect(0, 0, 20, 20), {reversed(rect(6, 6, 14, 14))}}};
  opt.angle_deg = 45.0;
  const auto z = fill_lines(frame, opt);
  opt.zigzag = false;
  const auto straight = fill_lines(frame, opt);
  CHECK(z.size() < straight.size() / 4);
  CHECK(total_length(z) > total_length(straight));
  for (const Polyline& l : z)
    for (std::size_t i = 0; i + 1 < l.size(); ++i) {
      CHECK(inside(frame[0], l[i]));
      CHECK(inside(frame[0], 0.5 * (l[i] + l[i + 1])));
    }
}

TEST_CASE("raster of random polygons stays inside (fixed seed)", "[engine][infill]") {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> radius(4.0, 10.0);
  for (int trial = 0; trial < 20; ++trial) {
    // A star-shaped polygon around the origin.
    Polygon star;
    const int n = 7 + trial % 9;
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * std::numbers::pi * i / n;
      const double r = radius(rng);
      star.push_back({r * std::cos(t), r * std::sin(t)});
    }
    const ExPolygons area_{{star, {}}};
    LineFillOptions opt;
    opt.spacing_mm = 0.7;
    opt.angle_deg = 13.0 * trial;
    opt.zigzag = trial % 2 == 0;
    for (const Polyline& l : fill_lines(area_, opt))
      for (std::size_t i = 0; i + 1 < l.size(); ++i)
        CHECK(inside(area_[0], 0.5 * (l[i] + l[i + 1]), 1e-6));
  }
}

TEST_CASE("infill spacing follows density", "[engine][infill]") {
  CHECK(infill_spacing_mm(0.45, 0.2, false) == Approx(2.25));
  CHECK(infill_spacing_mm(0.45, 0.2, true) == Approx(4.5));
  CHECK(infill_spacing_mm(0.45, 1.0, false) == Approx(0.45));
}

TEST_CASE("skin area is what the neighbours do not cover", "[engine][infill]") {
  const ExPolygons big{{rect(0, 0, 20, 20), {}}};
  const ExPolygons small{{rect(5, 5, 15, 15), {}}};
  const ExPolygons* above_small[] = {&small, &small};
  const ExPolygons* below_big[] = {&big, &big};
  // Covered above only in the middle: a top skin ring.
  const ExPolygons s = skin_area(big, above_small, true, below_big, true);
  CHECK(area(s) == Approx(400.0 - 100.0));
  // Fully covered: no skin.
  const ExPolygons* above_big[] = {&big, &big};
  CHECK(skin_area(big, above_big, true, below_big, true).empty());
  // Near the top of the stack: all skin.
  CHECK(area(skin_area(big, above_big, false, below_big, true)) == Approx(400.0));
  // One uncovered neighbour below is enough.
  const ExPolygons* below_mixed[] = {&big, &small};
  CHECK(area(skin_area(big, above_big, true, below_mixed, true)) == Approx(300.0));
}

TEST_CASE("solid covers give the same skins as skin_area, layer by layer", "[engine][infill]") {
  // Random rectangles per layer (fixed seed): windows of several lengths, both table levels,
  // the stack's ends, and top or bottom alone.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 8.0);
  std::vector<ExPolygons> stack(23);
  for (ExPolygons& l : stack) {
    const double x0 = u(rng), y0 = u(rng);
    l = {{rect(x0, y0, x0 + 10 + u(rng), y0 + 10 + u(rng)), {}}};
  }
  std::vector<const ExPolygons*> sections;
  for (const ExPolygons& l : stack) sections.push_back(&l);
  const ExPolygons infill{{rect(2, 2, 16, 16), {}}};
  for (auto [top, bottom] : {std::pair{3, 3}, std::pair{1, 4}, std::pair{5, 0}, std::pair{0, 2},
                             std::pair{8, 7}}) {
    const auto covers = solid_covers(sections, top, bottom, ExecutionPolicy::Seq);
    REQUIRE(covers.size() == stack.size());
    for (std::size_t i = 0; i < stack.size(); ++i) {
      std::vector<const ExPolygons*> above, below;
      for (std::size_t k = 1; k <= static_cast<std::size_t>(top) && i + k < stack.size(); ++k)
        above.push_back(sections[i + k]);
      for (std::size_t k = 1; k <= static_cast<std::size_t>(bottom) && k <= i; ++k)
        below.push_back(sections[i - k]);
      const bool complete = i + top < stack.size() && i >= static_cast<std::size_t>(bottom);
      const ExPolygons expected = skin_area(infill, above, i + top < stack.size(), below,
                                            i >= static_cast<std::size_t>(bottom));
      INFO("top " << top << " bottom " << bottom << " layer " << i);
      CHECK(covers[i].has_value() == complete);
      const ExPolygons skin = covers[i] ? difference_ex(infill, *covers[i]) : infill;
      CHECK(area(skin) == Approx(area(expected)).margin(1e-6));
      CHECK(area(difference_ex(skin, expected)) == Approx(0.0).margin(1e-6));
    }
  }
  CHECK_THROWS_AS(solid_covers(sections, 0, 0), InternalError);
}
