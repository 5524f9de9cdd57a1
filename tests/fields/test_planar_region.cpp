// PlanarRegion (exact per-layer sections) against brute force over every edge, and region
// fields evaluated from sections inside a FieldSet against the same fields from a grid.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "fields/field_set.hpp"
#include "fields/planar_region.hpp"
#include "test_support.hpp"

using namespace vgrade;
using namespace vgrade::fields;

namespace {

/// A star-shaped ring of n vertices around c with radii in [r0, r1], stretched by (sx, sy);
/// counter-clockwise unless `hole`.
Polygon star(std::mt19937& rng, Vec2 c, double r0, double r1, int n, double sx, double sy,
             bool hole) {
  std::uniform_real_distribution<double> r(r0, r1);
  Polygon p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    const double rad = r(rng);
    p.push_back({c.x + sx * rad * std::cos(a), c.y + sy * rad * std::sin(a)});
  }
  if (hole) std::reverse(p.begin(), p.end());
  return p;
}

std::vector<std::pair<Vec2, Vec2>> all_edges(const ExPolygons& region) {
  std::vector<std::pair<Vec2, Vec2>> e;
  auto ring = [&](const Polygon& r) {
    for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) e.push_back({r[j], r[i]});
  };
  for (const ExPolygon& ex : region) {
    ring(ex.contour);
    for (const Polygon& h : ex.holes) ring(h);
  }
  return e;
}

/// Even-odd crossing number over every edge (ray along +x), the textbook test.
bool brute_contains(const ExPolygons& region, Vec2 p) {
  bool in = false;
  for (const auto& [a, b] : all_edges(region))
    if ((a.y > p.y) != (b.y > p.y) && a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) > p.x)
      in = !in;
  return in;
}

/// Segment a→b against every edge, in the order of t.
std::vector<double> brute_crossings(const ExPolygons& region, Vec2 a, Vec2 b) {
  std::vector<double> t;
  const Vec2 d = b - a;
  for (const auto& [p, q] : all_edges(region)) {
    const Vec2 f = q - p;
    const double den = cross(d, f);
    if (den == 0.0) continue;
    const double s = cross(p - a, f) / den, u = cross(p - a, d) / den;
    if (s >= 0 && s <= 1 && u >= 0 && u <= 1) t.push_back(s);
  }
  std::sort(t.begin(), t.end());
  return t;
}

}  // namespace

TEST_CASE("planar region queries equal brute force over every edge on random regions",
          "[fields][sections][property]") {
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    // Round, long in x, or long in y (both sweep axes), few or many edges, with a hole.
    const double sx = trial % 3 == 1 ? 25.0 : 1.0, sy = trial % 3 == 2 ? 25.0 : 1.0;
    const int n = trial % 4 == 0 ? 2000 : 7 + trial;
    ExPolygons region(2);
    region[0].contour = star(rng, {0, 0}, 6, 10, n, sx, sy, false);
    region[0].holes.push_back(star(rng, {0, 0}, 2, 4, n / 2 + 3, sx, sy, true));
    region[1].contour = star(rng, {30 * sx, 0}, 1, 3, 9, sx, sy, false);
    const PlanarRegion index(region);
    INFO("trial " << trial << ", " << index.edge_count() << " edges");
    REQUIRE(index.edge_count() == all_edges(region).size());
    const double w = 35 * sx, h = 12 * sy;
    for (int k = 0; k < 300; ++k) {
      const Vec2 p{w * u(rng), h * u(rng)};
      REQUIRE(index.contains(p) == brute_contains(region, p));
      // Segments of every length, some axis-parallel.
      const double len = std::pow(10.0, 2.0 * u(rng));
      Vec2 q{p.x + len * sx * u(rng), p.y + len * sy * u(rng)};
      if (k % 7 == 0) q.y = p.y;
      if (k % 11 == 0) q.x = p.x;
      std::vector<double> t;
      index.crossings(p, q, t);
      std::sort(t.begin(), t.end());
      const std::vector<double> want = brute_crossings(region, p, q);
      REQUIRE(t.size() == want.size());
      for (std::size_t i = 0; i < t.size(); ++i) REQUIRE(t[i] == Approx(want[i]).margin(1e-12));
      // Between consecutive crossings the inside test is constant and flips across each.
      if (!t.empty() && t.size() < 50) {
        bool prev = index.contains(p + (q - p) * (0.5 * t[0]));
        for (std::size_t i = 0; i < t.size(); ++i) {
          const double next = i + 1 < t.size() ? t[i + 1] : 1.0;
          if (next - t[i] < 1e-9) continue;
          const bool now = index.contains(p + (q - p) * (0.5 * (t[i] + next)));
          CHECK(now != prev);
          prev = now;
        }
      }
    }
  }
}

TEST_CASE("segments through ring vertices, or ending on an edge, never miss the crossing",
          "[fields][sections][property]") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(0.01, 0.5);
  ExPolygons region(1);
  region[0].contour = star(rng, {0, 0}, 6, 10, 500, 1.0, 1.0, false);
  region[0].holes.push_back(star(rng, {0, 0}, 2, 4, 253, 1.0, 1.0, true));
  const PlanarRegion index(region);
  const auto edges = all_edges(region);
  std::size_t differing = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vec2 v = edges[static_cast<std::size_t>(k) % edges.size()].first;
    const double ang = M_PI * u(rng), len = r(rng);
    const Vec2 dir{std::cos(ang), std::sin(ang)};
    const Vec2 a = v - dir * len, b = v + dir * len;
    if (index.contains(a) == index.contains(b)) continue;
    ++differing;
    // Straight through the vertex ...
    std::vector<double> t;
    index.crossings(a, b, t);
    REQUIRE_FALSE(t.empty());
    // ... and as two segments that meet on it.
    t.clear();
    index.crossings(a, v, t);
    index.crossings(v, b, t);
    REQUIRE_FALSE(t.empty());
  }
  CHECK(differing > 1000);
}

TEST_CASE("a ray through a ring vertex counts once", "[fields][sections]") {
  // A diamond: a horizontal line through its left and right vertices.
  const ExPolygons diamond{{{{0, -1}, {1, 0}, {0, 1}, {-1, 0}}, {}}};
  const PlanarRegion r(diamond);
  CHECK(r.contains({0, 0}));
  CHECK(r.contains({-0.999, 0}));
  CHECK_FALSE(r.contains({-1.001, 0}));
  CHECK_FALSE(r.contains({1.001, 0}));
  CHECK_FALSE(r.contains({0, 1.001}));
  std::vector<double> t;
  r.crossings({-2, 0.5}, {2, 0.5}, t);
  std::sort(t.begin(), t.end());
  REQUIRE(t.size() == 2);
  CHECK(t[0] == Approx(0.375));
  CHECK(t[1] == Approx(0.625));
  CHECK(PlanarRegion().empty());
  CHECK_FALSE(PlanarRegion().contains({0, 0}));
}

namespace {

const TriangleMesh& cube() {
  static const TriangleMesh m = test::make_box({0, 0, 0}, {8, 8, 8});
  return m;
}

/// One channel over the cube: value 2 inside, 1 elsewhere.
ChannelSpec cube_channel(double blend_mm) {
  ChannelSpec ch;
  ch.name = "esp";
  ch.nominal = 1.0;
  ch.fields.push_back({"", RegionField{"cube", 2.0, blend_mm, Continuity::Linear}});
  return ch;
}

/// Sections of the cube at z = 1, 3, 5, 7, 9 (the last is above it), cut by hand.
PlanarSections cube_sections() {
  PlanarSections s;
  for (double z : {1.0, 3.0, 5.0, 7.0, 9.0}) {
    s.plane_z.push_back(z);
    ExPolygons cut;
    if (z < 8.0) cut.push_back({{{0, 0}, {8, 0}, {8, 8}, {0, 8}}, {}});
    s.parts["cube"].push_back(cut);
  }
  return s;
}

}  // namespace

TEST_CASE("a region without a blend is evaluated from exact sections, with no grid",
          "[fields][sections]") {
  const std::map<std::string, const TriangleMesh*> meshes{{"cube", &cube()}};
  CHECK(parts_for_sections({cube_channel(0.0)}, meshes) == std::vector<std::string>{"cube"});
  // A blend reads the grid's distance, signed by the section; the build part gets none.
  CHECK(parts_for_sections({cube_channel(0.5)}, meshes) == std::vector<std::string>{"cube"});
  CHECK(parts_for_sections({cube_channel(0.0)}, meshes, {}, "cube") ==
        std::vector<std::string>{"cube"});
  CHECK(parts_for_sections({cube_channel(0.5)}, meshes, {}, "cube").empty());

  const PlanarSections sections = cube_sections();
  FieldSetOptions options;
  options.sections = &sections;
  SdfSettings st;
  st.voxel_mm = 0.25;
  const FieldSet exact = build_field_set({cube_channel(0.0)}, meshes, st, "cube", options);
  const FieldSet grid = build_field_set({cube_channel(0.0)}, meshes, st, "cube");
  CHECK(exact.sdf_names().empty());
  CHECK(exact.finest_grid_voxel_mm() == 0.0);
  CHECK(grid.finest_grid_voxel_mm() == 0.25);
  CHECK(exact.piecewise_constant(0));
  CHECK_FALSE(grid.piecewise_constant(0));
  REQUIRE(exact.report().sections.size() == 1);
  CHECK(exact.report().sections[0].layers == 4);
  CHECK(exact.report().sections[0].edges == 16);

  // Away from the boundary both agree; on the planes the exact one is exact at any distance.
  Sampler se(exact), sg(grid);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 10.0);
  for (int layer = 0; layer < 5; ++layer) {
    for (int k = 0; k < 200; ++k) {
      const Vec3 p{u(rng), u(rng), sections.plane_z[static_cast<std::size_t>(layer)]};
      const bool inside = p.x >= 0 && p.x <= 8 && p.y >= 0 && p.y <= 8 && p.z <= 8;
      double ve = 0, vg = 0;
      exact.sample(0, std::span<const Vec3>(&p, 1), layer, std::span<double>(&ve, 1), se);
      grid.sample(0, std::span<const Vec3>(&p, 1), layer, std::span<double>(&vg, 1), sg);
      const double margin = std::min({std::fabs(p.x), std::fabs(p.x - 8), std::fabs(p.y),
                                      std::fabs(p.y - 8)});
      if (margin > 1e-9) CHECK(ve == (inside ? 2.0 : 1.0));
      if (margin > 0.5) CHECK(vg == ve);
    }
  }
  // Crossings of a segment through the cube's section are where x = 0 and x = 8.
  std::vector<double> t;
  exact.section_crossings(0, {-2, 4, 3}, {10, 4, 3}, 1, t);
  std::sort(t.begin(), t.end());
  REQUIRE(t.size() == 2);
  CHECK(t[0] == Approx(2.0 / 12.0).epsilon(1e-14));
  CHECK(t[1] == Approx(10.0 / 12.0).epsilon(1e-14));
  // Off its layer's plane a sample is a programming error, not a silent wrong value.
  const Vec3 off{4, 4, 3.5};
  double v = 0;
  CHECK_THROWS_AS(exact.sample(0, std::span<const Vec3>(&off, 1), 1, std::span<double>(&v, 1),
                               se),
                  InternalError);
  // The budget counts no grid for a sectioned part.
  FieldSetOptions tight = options;
  tight.budget.max_voxels = 10;
  CHECK_NOTHROW(check_field_set({cube_channel(0.0)}, meshes, st, "cube", tight));
  tight.sections = nullptr;
  CHECK_THROWS_AS(check_field_set({cube_channel(0.0)}, meshes, st, "cube", tight), InputError);
}

TEST_CASE("a ramp on a sectioned part takes its sign from the section and jumps on it",
          "[fields][sections]") {
  // Sections a little wider than the cube (x up to 8.3): the grid says x = 8.15 is outside,
  // the section says inside, and the section decides.
  PlanarSections sections;
  for (double z : {1.0, 3.0}) {
    sections.plane_z.push_back(z);
    sections.parts["cube"].push_back({{{{0, 0}, {8.3, 0}, {8.3, 8}, {0, 8}}, {}}});
  }
  const auto halo = [](bool clamp) { return test::halo_channel("cube", clamp); };
  const std::map<std::string, const TriangleMesh*> meshes{{"cube", &cube()}};
  FieldSetOptions options;
  options.sections = &sections;
  SdfSettings st;
  st.voxel_mm = 0.25;
  const FieldSet signed_set = build_field_set({halo(false)}, meshes, st, "other", options);
  const FieldSet grid_only = build_field_set({halo(false)}, meshes, st, "other");
  CHECK(signed_set.sdf_names() == std::vector<std::string>{"cube"});
  CHECK(signed_set.has_sections(0));
  CHECK_FALSE(grid_only.has_sections(0));
  Sampler a(signed_set), b(grid_only);
  auto at = [](const FieldSet& fs, Sampler& s, Vec3 p) {
    double v = 0;
    fs.sample(0, std::span<const Vec3>(&p, 1), 0, std::span<double>(&v, 1), s);
    return v;
  };
  CHECK(at(signed_set, a, {8.15, 4, 1}) == 1000.0);  // inside the section: no halo
  CHECK(at(grid_only, b, {8.15, 4, 1}) == Approx(1185.0).margin(2.0));
  CHECK(at(signed_set, a, {9.0, 4, 1}) == Approx(1100.0).margin(2.0));  // 1 mm out
  CHECK(at(signed_set, a, {4, 4, 1}) == 1000.0);
  // The jump is where the segment leaves the section, x = 8.3, not the grid's x = 8.
  std::vector<double> t;
  signed_set.section_crossings(0, {-2, 4, 3}, {10, 4, 3}, 1, t);
  std::sort(t.begin(), t.end());
  REQUIRE(t.size() == 2);
  CHECK(t[0] == Approx(2.0 / 12.0).epsilon(1e-14));
  CHECK(t[1] == Approx(10.3 / 12.0).epsilon(1e-14));
  // A clamped ramp is continuous at the surface: signed by the section, no jumps to find.
  const FieldSet clamped = build_field_set({halo(true)}, meshes, st, "other", options);
  CHECK_FALSE(clamped.has_sections(0));
  Sampler c(clamped);
  CHECK(at(clamped, c, {8.15, 4, 1}) == Approx(1200.0).margin(1e-9));  // d = -0.15 clamps to 0
}
