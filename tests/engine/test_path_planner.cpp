#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "engine/path_order.hpp"
#include "engine/path_planner.hpp"
#include "engine/slicer.hpp"
#include "io/mesh_reader.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

using test::rect;
using test::reversed;

LayerStack prism_stack(const ExPolygons& section, int layers, double height = 0.2) {
  return test::prism_stack(section, layers, height);
}

std::size_t count_kind(const LayerToolpaths& l, PathKind kind) {
  return static_cast<std::size_t>(
      std::count_if(l.paths.begin(), l.paths.end(), [&](const Path& p) { return p.kind == kind; }));
}

// Σ length × width × height over deposition segments, mm³.
double deposited_volume(const Toolpaths& t) {
  double v = 0.0;
  for (const LayerToolpaths& l : t.layers)
    for_each_segment(l, deposition_paths,
                     [&](const Segment& s) { v += s.length_mm() * l.width_mm[s.i] * l.height_mm; });
  return v;
}

ChannelSchema test_channels() {
  ChannelSchema c;
  c.add("esp", 1.0);
  c.add("power_w", 180.0);
  return c;
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool identical(const Toolpaths& a, const Toolpaths& b) {
  if (a.layers.size() != b.layers.size()) return false;
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    const LayerToolpaths& x = a.layers[i];
    const LayerToolpaths& y = b.layers[i];
    if (!same_bytes(x.points, y.points) || !same_bytes(x.width_mm, y.width_mm) ||
        !same_bytes(x.speed_mm_s, y.speed_mm_s) || !same_bytes(x.channel_values, y.channel_values) ||
        x.paths.size() != y.paths.size())
      return false;
    for (std::size_t k = 0; k < x.paths.size(); ++k)
      if (x.paths[k].kind != y.paths[k].kind || x.paths[k].first != y.paths[k].first ||
          x.paths[k].count != y.paths[k].count || x.paths[k].closed != y.paths[k].closed)
        return false;
  }
  return true;
}

}  // namespace

TEST_CASE("region settings validation names the field", "[engine][planner]") {
  RegionSettings s;
  CHECK_NOTHROW(s.validate());
  auto field_of = [](const RegionSettings& bad) {
    try {
      bad.validate("job.json");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  RegionSettings bad = s;
  bad.bead_width_mm = -0.4;
  CHECK(field_of(bad) == "bead_width_mm");
  bad = s;
  bad.infill_density = 1.5;
  CHECK(field_of(bad) == "infill_density");
  bad = s;
  bad.perimeters = -1;
  CHECK(field_of(bad) == "perimeters");
  bad = s;
  bad.top_solid_layers = -2;
  CHECK(field_of(bad) == "top_solid_layers");
  bad = s;
  bad.travel_speed_mm_s = 0.0;
  CHECK(field_of(bad) == "travel_speed_mm_s");
  bad = s;
  bad.infill_angle_deg = std::nan("");
  CHECK(field_of(bad) == "infill_angle_deg");
  CHECK_THROWS_AS(plan_toolpaths(prism_stack({}, 1), bad, {}), InputError);
}

TEST_CASE("nearest-neighbour order: closed loops start nearest, open paths may reverse",
          "[engine][planner]") {
  std::vector<OrderablePath> paths;
  paths.push_back({{{10, 0}, {20, 0}}, {}, false});                  // far open line
  paths.push_back({{{5, 5}, {6, 5}, {6, 6}, {5, 6}}, {}, true});     // square loop
  paths.push_back({{{3, 0}, {1, 0}}, {1.0, 2.0}, false});            // near line, reversed
  Vec2 at{0, 0};
  const auto order = order_nearest_neighbour(paths, at);
  REQUIRE(order.size() == 3);
  CHECK(order[0].points.front() == Vec2{1, 0});
  CHECK(order[0].width_mm == std::vector<double>{2.0, 1.0});
  CHECK(order[1].closed);
  CHECK(order[1].points.front() == Vec2{5, 5});
  CHECK(order[2].points.front() == Vec2{10, 0});
  CHECK(at == Vec2{20, 0});
  // Ties go to the lower index.
  std::vector<OrderablePath> tie{{{{1, 0}, {2, 0}}, {}, false}, {{{-1, 0}, {-2, 0}}, {}, false}};
  Vec2 origin{0, 0};
  CHECK(order_nearest_neighbour(tie, origin)[0].points.front() == Vec2{1, 0});
}

TEST_CASE("box stack: skins in the first and last layers only, sensible volume",
          "[engine][planner]") {
  const ExPolygons square{{rect(0, 0, 20, 20), {}}};
  const LayerStack stack = prism_stack(square, 100);
  RegionSettings s;
  s.zigzag = false;  // zig-zag connectors add material along the infill boundary
  PlanReport report;
  const Toolpaths t = plan_toolpaths(stack, s, test_channels(), {}, &report);
  REQUIRE(t.layers.size() == 100);
  CHECK(report.skin_layers == 6);
  for (const LayerToolpaths& l : t.layers) {
    const bool solid = l.index < 3 || l.index >= 97;
    CHECK((count_kind(l, PathKind::Skin) > 0) == solid);
    CHECK((count_kind(l, PathKind::Infill) > 0) == !solid);
    CHECK(count_kind(l, PathKind::OuterPerimeter) == 1);
    CHECK(count_kind(l, PathKind::Inset) == 1);
    CHECK(count_kind(l, PathKind::Skeleton) == 0);
    CHECK(l.z_mm == Approx(0.2 * (l.index + 1)));
    // Insets first by default: the outer loop follows the inset.
    std::size_t outer_at = 0, inset_at = 0;
    for (std::size_t k = 0; k < l.paths.size(); ++k) {
      if (l.paths[k].kind == PathKind::OuterPerimeter) outer_at = k;
      if (l.paths[k].kind == PathKind::Inset) inset_at = k;
    }
    CHECK(inset_at < outer_at);
    for (const Path& p : l.paths)
      if (p.kind == PathKind::OuterPerimeter)
        CHECK(path_length_mm(l, p) == Approx(4 * (20 - 0.45)).margin(1e-4));
  }
  // Expected material: the 0.9 mm perimeter band and the skins solid, the rest at 20 %.
  const double h = 0.2, core = std::pow(20.0 - 1.8, 2), band = 400.0 - core;
  const double expected = 100 * band * h + 6 * core * h + 94 * 0.2 * core * h;
  CHECK(deposited_volume(t) == Approx(expected).epsilon(0.02));
  CHECK(t.deposition_length_mm() == Approx(expected / (0.45 * h)).epsilon(0.02));

  // Zig-zag connectors run along at most the whole infill boundary of each layer.
  s.zigzag = true;
  const Toolpaths z = plan_toolpaths(stack, s, test_channels());
  const double extra = z.deposition_length_mm() - t.deposition_length_mm();
  CHECK(extra > 0.0);
  CHECK(extra < 100 * 4 * (20.0 - 1.8));
}

TEST_CASE("the double-bead wall plans to two open skeleton paths per layer and nothing else",
          "[engine][planner]") {
  const double w = 0.45;
  const LayerStack stack = prism_stack({{rect(-87.5, -w, 87.5, w), {}}}, 10);
  const Toolpaths t = plan_toolpaths(stack, RegionSettings{}, test_channels());
  for (const LayerToolpaths& l : t.layers) {
    std::size_t deposit = 0;
    for (const Path& p : l.paths) {
      if (p.kind == PathKind::Travel) continue;
      ++deposit;
      CHECK(p.kind == PathKind::Skeleton);
      CHECK_FALSE(p.closed);
      CHECK(path_length_mm(l, p) == Approx(175.0 - w).margin(1e-4));
    }
    CHECK(deposit == 2);
  }
}

TEST_CASE("every point carries the nominal channel values", "[engine][planner]") {
  const LayerStack stack =
      prism_stack({{rect(0, 0, 12, 8), {reversed(rect(3, 3, 5, 5))}}, {rect(20, 0, 30, 0.9), {}}},
                  8);
  RegionSettings s;
  s.infill_pattern = InfillPattern::Grid;
  const Toolpaths t = plan_toolpaths(stack, s, test_channels());
  CHECK(t.channels.names == std::vector<std::string>{"esp", "power_w"});
  for (const LayerToolpaths& l : t.layers) {
    REQUIRE(l.channel_count == 2);
    REQUIRE(l.channel_values.size() == 2 * l.points.size());
    for (std::size_t i = 0; i < l.points.size(); ++i) {
      CHECK(l.channel(i, 0) == 1.0f);
      CHECK(l.channel(i, 1) == 180.0f);
    }
    for (const Path& p : l.paths) {
      const float speed = l.speed_mm_s[p.first];
      switch (p.kind) {
        case PathKind::Travel: CHECK(speed == float(s.travel_speed_mm_s)); break;
        case PathKind::Infill: CHECK(speed == float(s.infill_speed_mm_s)); break;
        case PathKind::Skin: CHECK(speed == float(s.skin_speed_mm_s)); break;
        default: CHECK(speed == float(s.perimeter_speed_mm_s));
      }
    }
    CHECK(count_kind(l, PathKind::Skeleton) == 2);
  }
}

TEST_CASE("outer perimeter and first layer speeds", "[engine][planner]") {
  // A plate with a hole: the outermost loop of the contour and of the hole are outer loops.
  const LayerStack stack = prism_stack({{rect(0, 0, 12, 8), {reversed(rect(3, 3, 5, 5))}}}, 3);
  RegionSettings s;
  s.perimeters = 2;
  s.outer_perimeter_speed_mm_s = 7.0;
  s.perimeter_speed_mm_s = 11.0;
  s.first_layer_speed_mm_s = 3.0;
  const Toolpaths t = plan_toolpaths(stack, s, ChannelSchema{});
  REQUIRE(t.layers.size() == 3);
  std::size_t outer = 0;
  for (const LayerToolpaths& l : t.layers) {
    std::size_t outer_here = 0;
    for (const Path& p : l.paths) {
      const float speed = l.speed_mm_s[p.first];
      if (p.kind == PathKind::Travel) {
        CHECK(speed == float(s.travel_speed_mm_s));
      } else if (l.index == 0) {
        CHECK(speed == 3.0f);  // every deposition kind on layer 0
      } else if (p.kind == PathKind::OuterPerimeter) {
        CHECK(speed == 7.0f);
      } else if (p.kind == PathKind::Inset) {
        CHECK(speed == 11.0f);
      }
      if (p.kind == PathKind::OuterPerimeter) ++outer_here;
    }
    CHECK(outer_here == 2);  // the contour's and the hole's
    outer += outer_here;
  }
  CHECK(outer == 6);
}

TEST_CASE("planning is byte-identical serial and parallel", "[engine][planner]") {
  // A part whose top shrinks: skins appear at every step, islands at different heights.
  LayerStack stack;
  for (int i = 0; i < 60; ++i) {
    Layer l;
    l.index = i;
    l.z_bottom = 0.2 * i;
    l.z_top = 0.2 * (i + 1);
    const double s = 30.0 - 0.25 * i;
    l.polygons.push_back({rect(0, 0, s, s), {reversed(rect(8, 8, 12, 11))}});
    if (i % 20 < 12) l.polygons.push_back({rect(40, 0, 40 + 0.9, 25), {}});
    stack.layers.push_back(l);
  }
  RegionSettings s;
  s.infill_density = 0.3;
  PlanOptions seq;
  seq.policy = ExecutionPolicy::Seq;
  const Toolpaths a = plan_toolpaths(stack, s, test_channels(), seq);
  PlanOptions par;
  par.policy = ExecutionPolicy::Par;
  const Toolpaths b = plan_toolpaths(stack, s, test_channels(), par);
  Toolpaths c;
  {
    ThreadLimit one(1);
    c = plan_toolpaths(stack, s, test_channels(), par);
  }
  CHECK(identical(a, b));
  CHECK(identical(a, c));
  CHECK(a.segment_count() > 1000);
}

TEST_CASE("thin-wall meshes: walls become skeleton beads that deposit the sliced volume",
          "[engine][planner]") {
  for (const char* name : {"box_thinwall_40x40x30_w1.2.stl", "thinwall_two_hollow_squares.obj"}) {
    INFO(name);
    const LayerStack stack = slice_mesh(io::read_mesh(test::model_path(name)), SliceOptions{});
    REQUIRE(stack.layers.size() > 10);
    PlanReport report;
    const Toolpaths t = plan_toolpaths(stack, RegionSettings{}, test_channels(), {}, &report);
    const bool box = std::string(name).find("box") != std::string::npos;
    double sliced = 0.0;
    for (std::size_t i = 0; i < stack.layers.size(); ++i) {
      const Layer& layer = stack.layers[i];
      sliced += area(layer.polygons) * layer.height();
      const LayerToolpaths& l = t.layers[i];
      if (box && layer.z_top <= 1.2 + 1e-6) {  // the floor: loops and solid skin
        CHECK(count_kind(l, PathKind::OuterPerimeter) == 1);
        CHECK(count_kind(l, PathKind::Skin) > 0);
        continue;
      }
      // Walls only: closed beads, three per 1.2 mm wall, two per 1.05 mm wall.
      std::size_t beads = 0;
      for (const Path& p : l.paths) {
        if (p.kind == PathKind::Travel) continue;
        CHECK(p.kind == PathKind::Skeleton);
        CHECK(p.closed);
        ++beads;
      }
      CHECK(beads == (box ? 3u : 4u));
    }
    CHECK(deposited_volume(t) == Approx(sliced).epsilon(0.02));
    CHECK(report.dropped_paths == 0);
  }
}

TEST_CASE("benchy plans identically at any thread count and deposits a sensible volume",
          "[engine][planner][slow]") {
  const LayerStack stack =
      slice_mesh(io::read_mesh(test::model_path("benchy_80k.stl")), SliceOptions{});
  REQUIRE(stack.layers.size() == 240);
  PlanOptions seq;
  seq.policy = ExecutionPolicy::Seq;
  PlanReport report;
  const Toolpaths a = plan_toolpaths(stack, RegionSettings{}, test_channels(), seq, &report);
  const Toolpaths b = plan_toolpaths(stack, RegionSettings{}, test_channels());
  CHECK(identical(a, b));
  double sliced = 0.0;
  for (const Layer& l : stack.layers) sliced += area(l.polygons) * l.height();
  // Walls and skins are solid, the inside 20 %: between 60 % and 100 % of the solid volume.
  const double deposited = deposited_volume(a);
  CHECK(deposited > 0.6 * sliced);
  CHECK(deposited < 1.02 * sliced);
  CHECK(report.skin_layers > 6);
  CHECK(report.skeleton_paths > 0);
  // Every layer has a wall: closed loops, or skeleton beads where the part is thin (chimney).
  for (const LayerToolpaths& l : a.layers)
    CHECK(count_kind(l, PathKind::OuterPerimeter) + count_kind(l, PathKind::Skeleton) > 0);
}

TEST_CASE("settings steer order, pattern and raster angle", "[engine][planner]") {
  const LayerStack stack = prism_stack({{rect(0, 0, 20, 20), {}}}, 10);
  RegionSettings s;
  s.zigzag = false;
  s.outer_perimeter_first = true;
  const Toolpaths t = plan_toolpaths(stack, s, {});
  // Direction of an infill line, folded to [0°, 180°).
  auto direction_deg = [](const LayerToolpaths& l, const Path& p) {
    const Vec2 d = l.points[p.first + p.count - 1] - l.points[p.first];
    double a = std::atan2(d.y, d.x) * 180.0 / M_PI;
    if (a < 0) a += 180.0;
    return std::fmod(a, 180.0);
  };
  for (const LayerToolpaths& l : t.layers) {
    std::size_t outer_at = 0, inset_at = 0;
    for (std::size_t k = 0; k < l.paths.size(); ++k) {
      if (l.paths[k].kind == PathKind::OuterPerimeter) outer_at = k;
      if (l.paths[k].kind == PathKind::Inset) inset_at = k;
    }
    CHECK(outer_at < inset_at);
    const double expected = l.index % 2 == 0 ? 45.0 : 135.0;  // +90° every other layer
    for (const Path& p : l.paths)
      if (p.kind == PathKind::Infill || p.kind == PathKind::Skin)
        CHECK(direction_deg(l, p) == Approx(expected).margin(1e-6));
  }
  // Grid: both directions on the same layer, each at twice the line spacing.
  s.infill_pattern = InfillPattern::Grid;
  s.top_solid_layers = s.bottom_solid_layers = 0;
  const Toolpaths g = plan_toolpaths(stack, s, {});
  const Toolpaths lines = [&] {
    RegionSettings l = s;
    l.infill_pattern = InfillPattern::Lines;
    return plan_toolpaths(stack, l, {});
  }();
  const LayerToolpaths& layer = g.layers[4];
  std::size_t d45 = 0, d135 = 0;
  for (const Path& p : layer.paths) {
    if (p.kind != PathKind::Infill) continue;
    const double a = direction_deg(layer, p);
    if (std::fabs(a - 45.0) < 1e-6) ++d45;
    if (std::fabs(a - 135.0) < 1e-6) ++d135;
  }
  CHECK(d45 > 0);
  CHECK(d135 > 0);
  // Same material either way: grid lines are twice as far apart.
  CHECK(g.deposition_length_mm() == Approx(lines.deposition_length_mm()).epsilon(0.03));
}
