// Settings regions in the planner, on the example plate: a 40 x 40 x 3 mm plate with two round
// holes (r 4 mm at (10, 10) and (30, 30)) and 12 x 12 mm settings boxes around them, all sliced
// from the example's OBJ files.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/error.hpp"
#include "engine/path_planner.hpp"
#include "engine/settings_regions.hpp"
#include "engine/slicer.hpp"
#include "io/mesh_reader.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

constexpr double kBead = 0.5;

struct Plate {
  LayerStack stack;
  std::vector<ExPolygons> box_a, box_b;  // per layer
};

const Plate& plate() {
  static const Plate p = [] {
    const auto dir = test::source_path("examples/settings-infill");
    Plate out;
    SliceOptions so;
    so.layers.layer_height_mm = 0.5;
    out.stack = slice_mesh(io::read_mesh(dir / "plate_two_holes.obj"), so);
    for (const Layer& l : slice_mesh_at_layers(io::read_mesh(dir / "box_a.obj"), out.stack).layers)
      out.box_a.push_back(l.polygons);
    for (const Layer& l : slice_mesh_at_layers(io::read_mesh(dir / "box_b.obj"), out.stack).layers)
      out.box_b.push_back(l.polygons);
    return out;
  }();
  return p;
}

RegionSettings base_settings() {
  RegionSettings s;
  s.bead_width_mm = kBead;
  s.perimeters = 2;
  s.infill_density = 0.2;
  s.infill_angle_deg = 45.0;
  s.top_solid_layers = 0;
  s.bottom_solid_layers = 0;
  s.zigzag = false;  // every infill path is one raster line
  return s;
}

SettingsRegion region(const std::string& name, const std::vector<ExPolygons>& layers,
                      SettingsOverrides o) {
  SettingsRegion r;
  r.name = name;
  r.layers = layers;
  r.overrides = o;
  return r;
}

struct Box {
  double x0, y0, x1, y1;
  bool contains(Vec2 p, double inset = 0.0) const {
    return p.x > x0 + inset && p.x < x1 - inset && p.y > y0 + inset && p.y < y1 - inset;
  }
};
constexpr Box kBoxA{4, 4, 16, 16}, kBoxB{24, 24, 36, 36};


// Sorted distinct offsets of a layer's raster lines (kind, region) across the raster direction.
std::vector<double> line_offsets(const LayerToolpaths& l, PathKind kind, std::uint32_t region,
                                 double angle_deg) {
  const double a = angle_deg * std::numbers::pi / 180.0;
  const Vec2 n{-std::sin(a), std::cos(a)};
  std::vector<double> out;
  for (const Path& p : l.paths) {
    if (p.kind != kind || p.region != region) continue;
    REQUIRE(p.count == 2);
    const Vec2 m = (l.points[p.first] + l.points[p.first + 1]) * 0.5;
    out.push_back(dot(n, m));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(),
                        [](double x, double y) { return std::fabs(x - y) < 1e-6; }),
            out.end());
  return out;
}

// Every offset sits at (k + 1/2) · spacing and consecutive offsets are one spacing apart.
void check_spacing(const std::vector<double>& offsets, double spacing) {
  REQUIRE(offsets.size() >= 3);
  for (double o : offsets) {
    const double k = o / spacing - 0.5;
    CHECK(std::fabs(k - std::round(k)) < 1e-5);
  }
  for (std::size_t i = 1; i < offsets.size(); ++i)
    CHECK(offsets[i] - offsets[i - 1] == Approx(spacing).margin(1e-5));
}

std::vector<std::vector<Vec2>> perimeter_points(const Toolpaths& t) {
  std::vector<std::vector<Vec2>> out;
  for (const LayerToolpaths& l : t.layers)
    for (const Path& p : l.paths)
      if (p.kind == PathKind::OuterPerimeter || p.kind == PathKind::Inset) {
        CHECK(p.region == 0);
        out.emplace_back(l.points.begin() + p.first, l.points.begin() + p.first + p.count);
      }
  return out;
}

double infill_length(const Toolpaths& t, std::uint32_t region, std::size_t layer) {
  double s = 0.0;
  const LayerToolpaths& l = t.layers[layer];
  for (const Path& p : l.paths)
    if (p.kind == PathKind::Infill && p.region == region) s += path_length_mm(l, p);
  return s;
}

}  // namespace

TEST_CASE("settings regions: denser infill in the boxes, build perimeters unchanged",
          "[settings_regions]") {
  const Plate& pl = plate();
  REQUIRE(pl.stack.layers.size() == 6);
  const RegionSettings s = base_settings();
  const std::vector<SettingsRegion> regions{region("a", pl.box_a, {.infill_density = 0.8}),
                                            region("b", pl.box_b, {.infill_density = 0.8})};
  const ChannelSchema schema;
  PlanReport with_report, without_report;
  const Toolpaths with = plan_toolpaths(pl.stack, s, regions, schema, {}, &with_report);
  const Toolpaths without = plan_toolpaths(pl.stack, s, schema, {}, &without_report);

  // Build perimeters: the same loops, point for point, in the same order.
  const auto pw = perimeter_points(with), po = perimeter_points(without);
  REQUIRE(pw.size() == po.size());
  REQUIRE(pw.size() == 6u * 2u * 3u);  // 6 layers × 2 loops × (outline + 2 holes)
  for (std::size_t i = 0; i < pw.size(); ++i) CHECK(pw[i] == po[i]);
  CHECK(with_report.outer_loops == without_report.outer_loops);
  CHECK(with_report.inset_loops == without_report.inset_loops);

  for (std::size_t li = 0; li < with.layers.size(); ++li) {
    const LayerToolpaths& l = with.layers[li];
    const double angle = 45.0 + (li % 2 ? 90.0 : 0.0);
    check_spacing(line_offsets(l, PathKind::Infill, 0, angle), kBead / 0.2);
    check_spacing(line_offsets(l, PathKind::Infill, 1, angle), kBead / 0.8);
    check_spacing(line_offsets(l, PathKind::Infill, 2, angle), kBead / 0.8);
    for (const Path& p : l.paths) {
      if (p.kind != PathKind::Infill) continue;
      for (std::uint32_t k = 0; k < p.count; ++k) {
        const Vec2 q = l.points[p.first + k];
        if (p.region == 1) CHECK(kBoxA.contains(q, -1e-6));
        if (p.region == 2) CHECK(kBoxB.contains(q, -1e-6));
        if (p.region == 0) CHECK_FALSE((kBoxA.contains(q, 1e-6) || kBoxB.contains(q, 1e-6)));
      }
    }
    // Analytic lengths: a raster of spacing d over area A is about A / d long. Region piece:
    // 12 × 12 box minus the hole's 32-gon grown by the two perimeters (r ≈ 5 mm); the base:
    // the 38 × 38 infill square minus both boxes.
    const double hole = 0.5 * 32 * 25.0 * std::sin(2 * std::numbers::pi / 32);
    const double piece = 144.0 - hole;
    CHECK(infill_length(with, 1, li) == Approx(piece / (kBead / 0.8)).epsilon(0.05));
    CHECK(infill_length(with, 2, li) == Approx(piece / (kBead / 0.8)).epsilon(0.05));
    CHECK(infill_length(with, 0, li) == Approx((38.0 * 38.0 - 288.0) / (kBead / 0.2)).epsilon(0.05));
    // Without regions, the whole (38² − 2 holes) area at the base spacing.
    CHECK(infill_length(without, 0, li) ==
          Approx((38.0 * 38.0 - 2 * hole) / (kBead / 0.2)).epsilon(0.05));
  }
}

TEST_CASE("settings regions: infill = false leaves the box empty", "[settings_regions]") {
  const Plate& pl = plate();
  RegionSettings s = base_settings();
  s.top_solid_layers = 2;  // layers 0-1 and 4-5 are skin: infill = false removes skin too
  s.bottom_solid_layers = 2;
  const std::vector<SettingsRegion> regions{
      region("a", pl.box_a, {.infill = false}),
      region("b", pl.box_b, {.infill_density = 0.8})};
  const Toolpaths t = plan_toolpaths(pl.stack, s, regions, {});
  std::size_t skin_b = 0, infill_b = 0;
  for (const LayerToolpaths& l : t.layers) {
    for (const Path& p : l.paths) {
      if (p.kind == PathKind::Travel) continue;
      CHECK(p.region != 1);
      if (p.region == 2) (p.kind == PathKind::Skin ? skin_b : infill_b) += 1;
      if (p.kind != PathKind::Infill && p.kind != PathKind::Skin) continue;
      for (const Segment& seg : segments(l, p))
        for (int j = 0; j <= 16; ++j) {
          const Vec2 q = seg.a + (seg.b - seg.a) * (j / 16.0);
          CHECK_FALSE(kBoxA.contains(q, 0.5 * kBead));
        }
    }
  }
  CHECK(skin_b > 0);    // box b's skin stays solid ...
  CHECK(infill_b > 0);  // ... and its middle layers get its sparse infill
  // Solid skin inside box b: line spacing is one bead.
  const LayerToolpaths& l0 = t.layers[0];
  check_spacing(line_offsets(l0, PathKind::Skin, 2, 45.0), kBead);
}

TEST_CASE("settings regions: perimeters override adds loops inside the piece",
          "[settings_regions]") {
  const Plate& pl = plate();
  const RegionSettings s = base_settings();
  const std::vector<SettingsRegion> regions{
      region("a", pl.box_a, {.infill_density = 0.8, .perimeters = 1})};
  PlanReport report;
  const Toolpaths t = plan_toolpaths(pl.stack, s, regions, {}, {}, &report);
  // The piece (box minus the hole grown by the build's two loops, r ≈ 5 mm) is 1 mm = 2 beads
  // wide at its narrowest; one extra level gives a ring along the box and one around the hole.
  CHECK(report.region_loops == 6u * 2u);
  for (const LayerToolpaths& l : t.layers) {
    std::size_t loops = 0;
    for (const Path& p : l.paths) {
      if (p.region != 1) continue;
      if (p.kind == PathKind::Inset) {
        ++loops;
        CHECK(p.closed);
        for (std::uint32_t k = 0; k < p.count; ++k) CHECK(kBoxA.contains(l.points[p.first + k], 0.25 - 1e-6));
      } else {
        REQUIRE(p.kind == PathKind::Infill);
        // Infill of the piece stays 1 bead inside its outline (here: the box's sides) and
        // 1 bead outside the hole's grown 32-gon (r 5 mm, inscribed circle 5 cos(π/32) mm).
        for (std::uint32_t k = 0; k < p.count; ++k) {
          const Vec2 q = l.points[p.first + k];
          CHECK(kBoxA.contains(q, kBead - 1e-6));
          CHECK(length(q - Vec2{10, 10}) >= 5.0 * std::cos(std::numbers::pi / 32) + kBead - 1e-4);
        }
      }
    }
    CHECK(loops == 2);
  }
}

TEST_CASE("settings regions: the first region wins where they overlap", "[settings_regions]") {
  const Plate& pl = plate();
  const RegionSettings s = base_settings();
  // Region 2 covers the whole plate; region 1 (box a) is listed first and keeps its box.
  std::vector<ExPolygons> all(pl.stack.layers.size(),
                              ExPolygons{ExPolygon{{{-1, -1}, {41, -1}, {41, 41}, {-1, 41}}, {}}});
  const std::vector<SettingsRegion> regions{
      region("a", pl.box_a, {.infill_density = 0.8}),
      region("all", all, {.infill_density = 0.4, .infill_angle_deg = 0.0})};
  const Toolpaths t = plan_toolpaths(pl.stack, s, regions, {});
  for (std::size_t li = 0; li < t.layers.size(); ++li) {
    const LayerToolpaths& l = t.layers[li];
    check_spacing(line_offsets(l, PathKind::Infill, 1, 45.0 + (li % 2 ? 90.0 : 0.0)), kBead / 0.8);
    check_spacing(line_offsets(l, PathKind::Infill, 2, li % 2 ? 90.0 : 0.0), kBead / 0.4);
    for (const Path& p : l.paths) {
      if (p.kind != PathKind::Infill) continue;
      CHECK(p.region != 0);
      const Vec2 m = (l.points[p.first] + l.points[p.first + 1]) * 0.5;
      CHECK(p.region == (kBoxA.contains(m) ? 1u : 2u));
    }
  }
}

TEST_CASE("settings regions: identical serial and parallel", "[settings_regions]") {
  const Plate& pl = plate();
  RegionSettings s = base_settings();
  s.zigzag = true;
  s.top_solid_layers = s.bottom_solid_layers = 1;
  const std::vector<SettingsRegion> regions{
      region("a", pl.box_a, {.infill_density = 0.8, .perimeters = 1}),
      region("b", pl.box_b, {.infill = false})};
  PlanOptions seq, par;
  seq.policy = ExecutionPolicy::Seq;
  par.policy = ExecutionPolicy::Par;
  const Toolpaths a = plan_toolpaths(pl.stack, s, regions, {}, seq);
  const Toolpaths b = plan_toolpaths(pl.stack, s, regions, {}, par);
  REQUIRE(a.layers.size() == b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    const LayerToolpaths& x = a.layers[i];
    const LayerToolpaths& y = b.layers[i];
    REQUIRE(x.points.size() == y.points.size());
    CHECK(std::memcmp(x.points.data(), y.points.data(), x.points.size() * sizeof(Vec2)) == 0);
    REQUIRE(x.paths.size() == y.paths.size());
    for (std::size_t k = 0; k < x.paths.size(); ++k) {
      CHECK(x.paths[k].kind == y.paths[k].kind);
      CHECK(x.paths[k].region == y.paths[k].region);
      CHECK(x.paths[k].first == y.paths[k].first);
    }
  }
}

TEST_CASE("settings regions: bad overrides and layer counts", "[settings_regions]") {
  const Plate& pl = plate();
  const RegionSettings s = base_settings();
  std::vector<SettingsRegion> bad{region("a", pl.box_a, {.infill_density = 1.5})};
  CHECK_THROWS_AS(plan_toolpaths(pl.stack, s, bad, {}), InputError);
  bad = {region("a", pl.box_a, {.perimeters = -1})};
  CHECK_THROWS_AS(plan_toolpaths(pl.stack, s, bad, {}), InputError);
  std::vector<ExPolygons> short_layers = pl.box_a;
  short_layers.pop_back();
  bad = {region("a", short_layers, {})};
  CHECK_THROWS_AS(plan_toolpaths(pl.stack, s, bad, {}), InternalError);
  // A region that misses the part changes nothing.
  std::vector<ExPolygons> far(pl.stack.layers.size(),
                              ExPolygons{ExPolygon{{{100, 100}, {110, 100}, {110, 110}, {100, 110}}, {}}});
  const std::vector<SettingsRegion> none{region("far", far, {.infill_density = 1.0})};
  const Toolpaths x = plan_toolpaths(pl.stack, s, none, {});
  const Toolpaths y = plan_toolpaths(pl.stack, s, {});
  for (std::size_t i = 0; i < x.layers.size(); ++i) CHECK(x.layers[i].points == y.layers[i].points);
}
