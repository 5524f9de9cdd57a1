// Clipping parts on synthetic stacks: areas and volumes removed, several and overlapping parts,
// parts reaching outside the build, emptied layers, warnings, and the skins planning finds on
// the clipped geometry.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "engine/clipping.hpp"
#include "engine/path_planner.hpp"
#include "engine/slicer.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

using Catch::Matchers::Contains;
using test::rect;

constexpr double kHeight = 0.5;

/// `layers` layers of `section`, kHeight thick, from z = 0.
LayerStack prism_stack(const ExPolygons& section, int layers) {
  return test::prism_stack(section, layers, kHeight);
}

ExPolygons square(double x0, double y0, double x1, double y1) {
  return {{rect(x0, y0, x1, y1), {}}};
}

/// A clipping part with `section` in layers [first, last] of an n-layer stack.
ClippingPart part_in_layers(const std::string& name, const ExPolygons& section, std::size_t n,
                            std::size_t first, std::size_t last) {
  ClippingPart p;
  p.name = name;
  p.layers.resize(n);
  for (std::size_t i = first; i <= last && i < n; ++i) p.layers[i] = section;
  return p;
}

bool same_polygons(const ExPolygons& a, const ExPolygons& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].contour.size() != b[k].contour.size() || a[k].holes.size() != b[k].holes.size())
      return false;
    if (std::memcmp(a[k].contour.data(), b[k].contour.data(), a[k].contour.size() * sizeof(Vec2)))
      return false;
    for (std::size_t h = 0; h < a[k].holes.size(); ++h)
      if (a[k].holes[h] != b[k].holes[h]) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("a box inside the build removes its area from the layers it reaches, and no others",
          "[engine][clipping]") {
  const ExPolygons build = square(0, 0, 20, 20);
  LayerStack stack = prism_stack(build, 10);
  const LayerStack before = stack;
  const std::vector<ClippingPart> parts{part_in_layers("pocket", square(5, 5, 10, 10), 10, 2, 4)};
  const ClippingReport r = clip_layers(stack, parts);

  REQUIRE(stack.layers.size() == 10);
  REQUIRE(r.parts.size() == 1);
  const ClippingPartReport& p = r.parts[0];
  CHECK(p.name == "pocket");
  CHECK(p.layers_touched == 3);
  CHECK(p.layers_reached == 3);
  CHECK(p.area_removed_mm2 == Approx(75.0).epsilon(1e-9));
  CHECK(p.volume_removed_mm3 == Approx(75.0 * kHeight).epsilon(1e-9));
  CHECK(r.area_removed_mm2 == Approx(75.0).epsilon(1e-9));
  CHECK(r.layers_emptied == 0);
  CHECK(r.top_layers_removed == 0);
  for (std::size_t i = 0; i < 10; ++i) {
    const bool cut = i >= 2 && i <= 4;
    CHECK(r.layers[i].area_removed_mm2 == Approx(cut ? 25.0 : 0.0).margin(1e-9));
    CHECK(p.area_removed_mm2_by_layer[i] == Approx(cut ? 25.0 : 0.0).margin(1e-9));
    CHECK(area(stack.layers[i].polygons) == Approx(cut ? 375.0 : 400.0).epsilon(1e-9));
    if (cut) {
      REQUIRE(stack.layers[i].polygons.size() == 1);
      CHECK(stack.layers[i].polygons[0].holes.size() == 1);  // the pocket is a hole
    } else {
      CHECK(same_polygons(stack.layers[i].polygons, before.layers[i].polygons));  // untouched
    }
  }
  CHECK(clipping_warnings(r, "cube").empty());
}

TEST_CASE("a part reaching outside the build counts only the build's material it removes",
          "[engine][clipping]") {
  LayerStack stack = prism_stack(square(0, 0, 20, 20), 4);
  const std::vector<ClippingPart> parts{part_in_layers("corner", square(15, 15, 25, 25), 4, 0, 3)};
  const ClippingReport r = clip_layers(stack, parts);
  CHECK(r.parts[0].section_area_mm2 == Approx(4 * 100.0));
  CHECK(r.parts[0].area_removed_mm2 == Approx(4 * 25.0));
  for (const Layer& l : stack.layers) {
    CHECK(area(l.polygons) == Approx(375.0));
    for (const ExPolygon& e : l.polygons)
      for (const Vec2& v : e.contour) CHECK((v.x <= 20.0 + 1e-9 && v.y <= 20.0 + 1e-9));
  }
}

TEST_CASE("overlapping clipping parts: each counts its own overlap, the layer their union",
          "[engine][clipping]") {
  LayerStack stack = prism_stack(square(0, 0, 20, 20), 3);
  const std::vector<ClippingPart> parts{part_in_layers("a", square(0, 0, 10, 10), 3, 0, 0),
                                        part_in_layers("b", square(5, 0, 15, 10), 3, 0, 1)};
  const ClippingReport r = clip_layers(stack, parts);
  CHECK(r.parts[0].area_removed_mm2 == Approx(100.0));
  CHECK(r.parts[1].area_removed_mm2 == Approx(200.0));
  CHECK(r.parts[0].layers_touched == 1);
  CHECK(r.parts[1].layers_touched == 2);
  CHECK(r.layers[0].area_removed_mm2 == Approx(150.0));  // the union, once
  CHECK(r.layers[1].area_removed_mm2 == Approx(100.0));
  CHECK(r.layers[2].area_removed_mm2 == 0.0);
  CHECK(r.area_removed_mm2 == Approx(250.0));
  CHECK(r.volume_removed_mm3 == Approx(250.0 * kHeight));
  CHECK(area(stack.layers[0].polygons) == Approx(250.0));
}

TEST_CASE("a clipping part that touches nothing changes nothing and is warned about with numbers",
          "[engine][clipping]") {
  LayerStack stack = prism_stack(square(0, 0, 20, 20), 6);
  const LayerStack before = stack;
  const std::vector<ClippingPart> parts{
      part_in_layers("far_above", {}, 6, 0, 0),                   // reaches no layer
      part_in_layers("beside", square(30, 0, 40, 10), 6, 1, 3)};  // layers, but no material
  const ClippingReport r = clip_layers(stack, parts);
  for (std::size_t i = 0; i < 6; ++i)
    CHECK(same_polygons(stack.layers[i].polygons, before.layers[i].polygons));
  CHECK(r.area_removed_mm2 == 0.0);
  CHECK(r.parts[0].layers_reached == 0);
  CHECK(r.parts[1].layers_reached == 3);
  CHECK(r.parts[1].layers_touched == 0);
  const std::vector<std::string> w = clipping_warnings(r, "cube");
  REQUIRE(w.size() == 2);
  CHECK_THAT(w[0], Contains("clipping part 'far_above' removes nothing from build part 'cube'"));
  CHECK_THAT(w[0], Contains("none of the build's 6 layers (z 0.00–3.00 mm)"));
  CHECK_THAT(w[1], Contains("clipping part 'beside' removes nothing"));
  CHECK_THAT(w[1], Contains("reach 3 of the build's 6 layers (300.00 mm² in all)"));
}

TEST_CASE("whole layers removed: kept in the middle and at the bottom, removed at the top",
          "[engine][clipping]") {
  const ExPolygons everything = square(-5, -5, 25, 25);
  SECTION("a slab in the middle is kept as empty layers, with a warning about the gap") {
    LayerStack stack = prism_stack(square(0, 0, 20, 20), 10);
    const std::vector<ClippingPart> parts{part_in_layers("slab", everything, 10, 4, 5)};
    const ClippingReport r = clip_layers(stack, parts);
    REQUIRE(stack.layers.size() == 10);
    CHECK(stack.layers[4].polygons.empty());
    CHECK(stack.layers[5].polygons.empty());
    CHECK(stack.layers[4].index == 4);
    CHECK(r.layers_emptied == 2);
    CHECK(r.top_layers_removed == 0);
    CHECK(r.parts[0].area_removed_mm2 == Approx(800.0));
    const auto w = clipping_warnings(r, "cube");
    REQUIRE(w.size() == 1);
    CHECK_THAT(w[0], Contains("layers 4–5 (z 2.00–3.00 mm)"));
    CHECK_THAT(w[0], Contains("printed over a 1.00 mm gap"));
  }
  SECTION("the bottom layers: kept, and the first printed layer is said to float") {
    LayerStack stack = prism_stack(square(0, 0, 20, 20), 10);
    const std::vector<ClippingPart> parts{part_in_layers("base", everything, 10, 0, 2)};
    const ClippingReport r = clip_layers(stack, parts);
    REQUIRE(stack.layers.size() == 10);
    CHECK(stack.layers[0].polygons.empty());
    CHECK(stack.layers[3].polygons.size() == 1);
    const auto w = clipping_warnings(r, "cube");
    REQUIRE(w.size() == 1);
    CHECK_THAT(w[0], Contains("layers 0–2"));
    CHECK_THAT(w[0], Contains("first printed layer starts 1.50 mm above the build's bottom"));
  }
  SECTION("the top layers have nothing left to print and are removed") {
    LayerStack stack = prism_stack(square(0, 0, 20, 20), 10);
    const std::vector<ClippingPart> parts{part_in_layers("lid", everything, 10, 7, 9)};
    const ClippingReport r = clip_layers(stack, parts);
    CHECK(stack.layers.size() == 7);
    CHECK(stack.layers.back().index == 6);
    CHECK(r.layers.size() == 10);
    CHECK(r.layers_emptied == 3);
    CHECK(r.top_layers_removed == 3);
    CHECK(r.parts[0].volume_removed_mm3 == Approx(3 * 400.0 * kHeight));
    CHECK(clipping_warnings(r, "cube").empty());
  }
  SECTION("everything: no layers are left") {
    LayerStack stack = prism_stack(square(0, 0, 20, 20), 4);
    const std::vector<ClippingPart> parts{part_in_layers("all", everything, 4, 0, 3)};
    const ClippingReport r = clip_layers(stack, parts);
    CHECK(stack.layers.empty());
    CHECK(r.top_layers_removed == 4);
    CHECK(r.area_removed_mm2 == Approx(1600.0));
  }
}

TEST_CASE("a clipping face grazing a wall leaves no sliver", "[engine][clipping]") {
  LayerStack stack = prism_stack(square(0, 0, 20, 20), 2);
  // Shares the build's walls up to a few Clipper units.
  const std::vector<ClippingPart> parts{
      part_in_layers("flush", square(-1, -1e-5, 20.00002, 20), 2, 0, 0)};
  const ClippingReport r = clip_layers(stack, parts);
  CHECK(stack.layers[0].polygons.empty());
  CHECK(r.layers_emptied == 1);
}

TEST_CASE("a layer count that differs from the stack's is an internal error",
          "[engine][clipping]") {
  LayerStack stack = prism_stack(square(0, 0, 20, 20), 3);
  const std::vector<ClippingPart> parts{part_in_layers("short", square(0, 0, 1, 1), 2, 0, 1)};
  CHECK_THROWS_AS(clip_layers(stack, parts), InternalError);
}

TEST_CASE("clipping is identical serial and parallel", "[engine][clipping][determinism]") {
  std::vector<ClippingPart> parts;
  const char* names[] = {"p0", "p1", "p2", "p3", "p4"};
  for (int k = 0; k < 5; ++k)
    parts.push_back(part_in_layers(names[k],
                                   square(3.0 * k, 1.0 * k, 3.0 * k + 4.5, 1.0 * k + 7.25), 200,
                                   static_cast<std::size_t>(10 * k), 150));
  LayerStack serial = prism_stack(square(0, 0, 20, 20), 200);
  LayerStack parallel = serial;
  ClippingOptions seq;
  seq.policy = ExecutionPolicy::Seq;
  const ClippingReport a = clip_layers(serial, parts, seq);
  const ClippingReport b = clip_layers(parallel, parts);
  REQUIRE(serial.layers.size() == parallel.layers.size());
  for (std::size_t i = 0; i < serial.layers.size(); ++i)
    CHECK(same_polygons(serial.layers[i].polygons, parallel.layers[i].polygons));
  CHECK(std::memcmp(&a.area_removed_mm2, &b.area_removed_mm2, sizeof(double)) == 0);
  for (std::size_t k = 0; k < parts.size(); ++k)
    CHECK(a.parts[k].area_removed_mm2_by_layer == b.parts[k].area_removed_mm2_by_layer);
}

TEST_CASE("skins are planned on the clipped geometry: a floor under a pocket, a roof over a cave",
          "[engine][clipping][path_planner]") {
  // 20 layers of a 20 mm square; a 10 mm pocket open at the top (layers 12–19) and a closed
  // cave (layers 4–7). Planning must see a new top surface under both and a new bottom surface
  // over the cave.
  const int n = 20;
  LayerStack stack = prism_stack(square(0, 0, 20, 20), n);
  const ExPolygons hole = square(5, 5, 15, 15);
  const std::vector<ClippingPart> parts{part_in_layers("pocket", hole, n, 12, 19),
                                        part_in_layers("cave", hole, n, 4, 7)};
  clip_layers(stack, parts);
  RegionSettings s;
  s.bead_width_mm = 0.5;
  s.top_solid_layers = 2;
  s.bottom_solid_layers = 2;
  s.infill_density = 0.2;
  ChannelSchema channels;
  const Toolpaths t = plan_toolpaths(stack, s, channels);
  REQUIRE(t.layers.size() == static_cast<std::size_t>(n));
  // Skin length inside the hole's footprint (shrunk by a bead), per layer.
  auto skin_inside = [&](std::size_t i) {
    double len = 0.0;
    const LayerToolpaths& l = t.layers[i];
    const auto skin = [](const Path& p) { return p.kind == PathKind::Skin; };
    for_each_segment(l, skin, [&](const Segment& s) {
      const Vec2 m = (s.a + s.b) * 0.5;
      if (m.x > 5.5 && m.x < 14.5 && m.y > 5.5 && m.y < 14.5) len += s.length_mm();
    });
    return len;
  };
  auto deposits_inside = [&](std::size_t i) {
    const LayerToolpaths& l = t.layers[i];
    for (const Path& p : l.paths) {
      if (p.kind == PathKind::Travel) continue;
      for (std::uint32_t k = 0; k < p.count; ++k) {
        const Vec2 v = l.points[p.first + k];
        if (v.x > 5.2 && v.x < 14.8 && v.y > 5.2 && v.y < 14.8) return true;
      }
    }
    return false;
  };
  // Floors under the pocket and the cave (top skins), a roof over the cave (bottom skins).
  for (std::size_t i : {10u, 11u, 2u, 3u, 8u, 9u}) {
    INFO("layer " << i);
    CHECK(skin_inside(i) > 50.0);
  }
  // Inside the removed volume: no material at all.
  for (std::size_t i : {4u, 5u, 6u, 7u, 12u, 15u, 19u}) {
    INFO("layer " << i);
    CHECK_FALSE(deposits_inside(i));
  }
  // Without clipping the same layers have no skin over the middle.
  const LayerStack solid = prism_stack(square(0, 0, 20, 20), n);
  const Toolpaths u = plan_toolpaths(solid, s, channels);
  for (std::size_t i : {3u, 8u, 10u}) {
    const LayerToolpaths& l = u.layers[i];
    const auto skins = std::count_if(l.paths.begin(), l.paths.end(),
                                     [](const Path& p) { return p.kind == PathKind::Skin; });
    CHECK(skins == 0);
  }
}
