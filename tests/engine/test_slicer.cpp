// Slicer: analytic per-layer areas of procedural meshes, vertices on planes, rotated
// directions, broken meshes, determinism and volume on real models.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <random>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "engine/polygon_ops.hpp"
#include "engine/slicer.hpp"
#include "core/atomic_file.hpp"
#include "io/layers_json.hpp"
#include "io/mesh_reader.hpp"
#include "render/svg_writer.hpp"
#include "test_support.hpp"

using namespace vgrade;
using vgrade::test::make_box;
using vgrade::test::make_cylinder;
using vgrade::test::make_sphere;
using vgrade::test::make_torus;
using vgrade::test::mesh_volume;

namespace {

SliceOptions with_height(double h) {
  SliceOptions opt;
  opt.layers.layer_height_mm = h;
  return opt;
}

/// Area of a regular n-gon with circumradius rho.
double ngon_area(int n, double rho) { return 0.5 * n * rho * rho * std::sin(2.0 * M_PI / n); }

/// The meshes below are surfaces of revolution made of planar trapezoids, so a horizontal
/// section is a regular n-gon whose circumradius is the (rho, z) profile polygon's crossing at
/// z. Returns all crossings of the closed profile with the line z, ascending.
std::vector<double> profile_crossings(const std::vector<Vec2>& profile_rho_z, double z) {
  std::vector<double> out;
  const std::size_t n = profile_rho_z.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = profile_rho_z[i], b = profile_rho_z[(i + 1) % n];
    if ((a.y < z) != (b.y < z)) out.push_back(a.x + (z - a.y) / (b.y - a.y) * (b.x - a.x));
  }
  std::sort(out.begin(), out.end());
  return out;
}

double stack_volume(const LayerStack& stack) {
  double v = 0.0;
  for (const Layer& l : stack.layers) v += area(l.polygons) * l.height();
  return v;
}

/// A prism over `base` (CCW) with vertex rings at every z in `levels` (ascending), caps
/// fan-triangulated from the first base vertex (base must be star-shaped from it).
TriangleMesh make_prism(const Polygon& base, const std::vector<double>& levels) {
  TriangleMesh m;
  const auto n = static_cast<std::uint32_t>(base.size());
  for (double z : levels)
    for (const Vec2& p : base) m.vertices.push_back({p.x, p.y, z});
  const auto rings = static_cast<std::uint32_t>(levels.size());
  for (std::uint32_t r = 0; r + 1 < rings; ++r)
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t j = (i + 1) % n;
      const std::uint32_t a = r * n + i, b = r * n + j, c = (r + 1) * n + j, d = (r + 1) * n + i;
      m.faces.push_back({a, b, c});
      m.faces.push_back({a, c, d});
    }
  const std::uint32_t top = (rings - 1) * n;
  for (std::uint32_t i = 1; i + 1 < n; ++i) {
    m.faces.push_back({0, i + 1, i});
    m.faces.push_back({top, top + i, top + i + 1});
  }
  return m;
}

void require_identical(const LayerStack& a, const LayerStack& b) {
  REQUIRE(a.layers.size() == b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    const ExPolygons& pa = a.layers[i].polygons;
    const ExPolygons& pb = b.layers[i].polygons;
    REQUIRE(pa.size() == pb.size());
    for (std::size_t k = 0; k < pa.size(); ++k) {
      REQUIRE(pa[k].contour.size() == pb[k].contour.size());
      REQUIRE(std::memcmp(pa[k].contour.data(), pb[k].contour.data(),
                          pa[k].contour.size() * sizeof(Vec2)) == 0);
      REQUIRE(pa[k].holes.size() == pb[k].holes.size());
      for (std::size_t h = 0; h < pa[k].holes.size(); ++h) {
        REQUIRE(pa[k].holes[h].size() == pb[k].holes[h].size());
        REQUIRE(std::memcmp(pa[k].holes[h].data(), pb[k].holes[h].data(),
                            pa[k].holes[h].size() * sizeof(Vec2)) == 0);
      }
    }
  }
}

constexpr double kAreaTol = 1e-6;  // relative; Clipper rounds to 1e-5 mm

}  // namespace

TEST_CASE("cube: every layer is the full square", "[engine][slicer]") {
  const LayerStack stack = slice_mesh(make_box({-5, -5, 0}, {15, 15, 20}), with_height(0.2));
  REQUIRE(stack.layers.size() == 100);
  for (const Layer& l : stack.layers) {
    REQUIRE(l.polygons.size() == 1);
    CHECK(l.polygons[0].holes.empty());
    CHECK(signed_area(l.polygons[0].contour) == Approx(400.0).epsilon(kAreaTol));
  }
  CHECK(stack.report.open_loops_closed == 0);
  CHECK(stack.report.open_loops_dropped == 0);
  CHECK(stack.report.degenerate_faces == 0);
}

TEST_CASE("cylinder: regular polygon sections", "[engine][slicer]") {
  const int n = 64;
  const LayerStack stack = slice_mesh(make_cylinder(10.0, 10.0, n, {1, 2, 3}), with_height(0.3));
  REQUIRE(stack.layers.size() == 34);
  CHECK(stack.layers.front().z_bottom == 3.0);
  for (const Layer& l : stack.layers) {
    if (l.z_slice > 13.0) {
      CHECK(l.polygons.empty());
      continue;
    }
    REQUIRE(l.polygons.size() == 1);
    CHECK(area(l.polygons) == Approx(ngon_area(n, 10.0)).epsilon(kAreaTol));
  }
}

TEST_CASE("sphere: sections follow the polygonal profile", "[engine][slicer]") {
  const int rings = 24, segments = 40;
  const double r = 10.0;
  const LayerStack stack = slice_mesh(make_sphere(r, rings, segments), with_height(0.2));
  std::vector<Vec2> profile{{0.0, -r}};
  for (int i = 1; i < rings; ++i) {
    const double phi = -M_PI / 2 + M_PI * i / rings;
    profile.push_back({r * std::cos(phi), r * std::sin(phi)});
  }
  profile.push_back({0.0, r});
  REQUIRE(stack.layers.size() == 100);
  for (const Layer& l : stack.layers) {
    const auto rho = profile_crossings(profile, l.z_slice);  // closed via the axis segment
    REQUIRE(!rho.empty());
    REQUIRE(l.polygons.size() == 1);
    CHECK(area(l.polygons) == Approx(ngon_area(segments, rho.back())).epsilon(kAreaTol));
  }
}

TEST_CASE("torus: one contour and one hole per layer, exact annulus", "[engine][slicer]") {
  const int nu = 48, nv = 20;
  const double R = 10.0, r = 3.0;
  const LayerStack stack = slice_mesh(make_torus(R, r, nu, nv, {0, 0, 5}), with_height(0.25));
  std::vector<Vec2> profile;
  for (int j = 0; j < nv; ++j) {
    const double v = 2.0 * M_PI * j / nv;
    profile.push_back({R + r * std::cos(v), 5.0 + r * std::sin(v)});
  }
  REQUIRE(!stack.layers.empty());
  for (const Layer& l : stack.layers) {
    const auto rho = profile_crossings(profile, l.z_slice);
    if (rho.size() != 2) {
      CHECK(l.polygons.empty());
      continue;
    }
    REQUIRE(l.polygons.size() == 1);
    REQUIRE(l.polygons[0].holes.size() == 1);
    CHECK(signed_area(l.polygons[0].contour) > 0.0);
    CHECK(signed_area(l.polygons[0].holes[0]) < 0.0);
    CHECK(area(l.polygons) ==
          Approx(ngon_area(nu, rho[1]) - ngon_area(nu, rho[0])).epsilon(kAreaTol));
  }
}

TEST_CASE("vertices exactly on the slice planes", "[engine][slicer]") {
  // 0.25 mm layers from z = 0: planes at 0.125 + 0.25 k, exact in binary.
  SliceOptions opt = with_height(0.25);

  SECTION("L-shaped prism with a vertex ring on every plane") {
    const Polygon L{{0, 0}, {10, 0}, {10, 4}, {4, 4}, {4, 10}, {0, 10}};
    const double top = 3.0;
    const auto planned = plan_layers(0.0, top, opt.layers);
    std::vector<double> levels{0.0};
    for (const Layer& l : planned) levels.push_back(l.z_slice);
    levels.push_back(top);
    const LayerStack stack = slice_mesh(make_prism(L, levels), opt);
    REQUIRE(stack.layers.size() == 12);
    for (const Layer& l : stack.layers) {
      REQUIRE(l.polygons.size() == 1);
      CHECK(l.polygons[0].contour.size() == 6);  // no duplicate or extra points survive
      CHECK(area(l.polygons) == Approx(64.0).epsilon(kAreaTol));
    }
    CHECK(stack.report.open_loops_closed == 0);
    CHECK(stack.report.open_loops_dropped == 0);
  }

  SECTION("octahedron with its equator on a plane") {
    const double zc = 1.125, hh = 1.125, a = 5.0;
    TriangleMesh m;
    m.vertices = {{a, 0, zc},  {0, a, zc},  {-a, 0, zc}, {0, -a, zc},
                  {0, 0, zc - hh}, {0, 0, zc + hh}};
    for (std::uint32_t i = 0; i < 4; ++i) {
      const std::uint32_t j = (i + 1) % 4;
      m.faces.push_back({i, j, 5});
      m.faces.push_back({j, i, 4});
    }
    REQUIRE(mesh_volume(m) > 0.0);
    const LayerStack stack = slice_mesh(m, opt);
    REQUIRE(stack.layers.size() == 9);
    for (const Layer& l : stack.layers) {
      const double half_diag = a * (1.0 - std::fabs(l.z_slice - zc) / hh);
      // Absolute margin: points are rounded to 1e-5 mm, which matters on the small sections.
      CHECK(area(l.polygons) == Approx(2.0 * half_diag * half_diag).margin(1e-4));
    }
    REQUIRE(stack.layers[4].z_slice == zc);
    REQUIRE(stack.layers[4].polygons.size() == 1);
    CHECK(stack.layers[4].polygons[0].contour.size() == 4);
  }
}

TEST_CASE("slicing direction rotates the frame", "[engine][slicer]") {
  const TriangleMesh box = make_box({0, 0, 0}, {30, 20, 10});
  SliceOptions opt = with_height(0.5);

  SECTION("along +x: y-z sections") {
    opt.direction = {1, 0, 0};
    const LayerStack stack = slice_mesh(box, opt);
    REQUIRE(stack.layers.size() == 60);
    for (const Layer& l : stack.layers) CHECK(area(l.polygons) == Approx(200.0).epsilon(1e-6));
    // A slicing-frame point on the first plane maps back to machine x = z_slice.
    const Layer& l0 = stack.layers.front();
    const Vec2 p = l0.polygons.at(0).contour.at(0);
    const Vec3 machine = stack.to_machine.apply({p.x, p.y, l0.z_slice});
    CHECK(machine.x == Approx(0.25).margin(1e-9));
    CHECK(machine.y >= -1e-6);
    CHECK(machine.y <= 20.0 + 1e-6);
  }
  SECTION("along -z: upside down, same areas") {
    opt.direction = {0, 0, -2};  // not unit: normalised
    const LayerStack stack = slice_mesh(box, opt);
    REQUIRE(stack.layers.size() == 20);
    for (const Layer& l : stack.layers) CHECK(area(l.polygons) == Approx(600.0).epsilon(1e-6));
    const Vec3 up = stack.to_machine.apply_linear({0, 0, 1});
    CHECK(up.z == Approx(-1.0));
  }
  SECTION("oblique: volume is kept") {
    opt.direction = {1, 1, 1};
    opt.layers.layer_height_mm = 0.1;
    const LayerStack stack = slice_mesh(box, opt);
    CHECK(stack_volume(stack) == Approx(6000.0).epsilon(0.005));
  }
  SECTION("zero direction is an input error") {
    opt.direction = {0, 0, 0};
    CHECK_THROWS_AS(slice_mesh(box, opt), InputError);
  }
}

TEST_CASE("open mesh: chains are closed within the gap tolerance", "[engine][slicer]") {
  TriangleMesh box = make_box({0, 0, 0}, {20, 1.5, 4});
  // Faces 8 and 9 are the x = 0 side (1.5 mm wide): remove them.
  box.faces.erase(box.faces.begin() + 8, box.faces.begin() + 10);
  SliceOptions opt = with_height(0.5);
  opt.close_gap_mm = 2.0;
  const LayerStack closed = slice_mesh(box, opt);
  REQUIRE(closed.layers.size() == 8);
  for (const Layer& l : closed.layers) {
    REQUIRE(l.polygons.size() == 1);
    CHECK(area(l.polygons) == Approx(30.0).epsilon(kAreaTol));
  }
  CHECK(closed.report.open_loops_closed == 8);
  CHECK(closed.report.open_loops_dropped == 0);

  opt.close_gap_mm = 1.0;
  const LayerStack dropped = slice_mesh(box, opt);
  for (const Layer& l : dropped.layers) CHECK(l.polygons.empty());
  CHECK(dropped.report.open_loops_closed == 0);
  CHECK(dropped.report.open_loops_dropped == 8);
}

TEST_CASE("degenerate faces are ignored and counted", "[engine][slicer]") {
  TriangleMesh box = make_box({0, 0, 0}, {10, 10, 10});
  box.faces.push_back({0, 0, 7});
  box.faces.push_back({1, 99, 2});
  const LayerStack stack = slice_mesh(box, with_height(1.0));
  CHECK(stack.report.degenerate_faces == 2);
  for (const Layer& l : stack.layers) CHECK(area(l.polygons) == Approx(100.0));
}

TEST_CASE("two shells: disjoint parts and a void", "[engine][slicer]") {
  TriangleMesh m = make_box({0, 0, 0}, {10, 10, 10});
  TriangleMesh inner = make_box({3, 3, 3}, {7, 7, 7});
  const auto offset = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (auto f : inner.faces) m.faces.push_back({f[0] + offset, f[2] + offset, f[1] + offset});
  const LayerStack stack = slice_mesh(m, with_height(1.0));
  for (const Layer& l : stack.layers) {
    const bool in_void = l.z_slice > 3.0 && l.z_slice < 7.0;
    REQUIRE(l.polygons.size() == 1);
    CHECK(l.polygons[0].holes.size() == (in_void ? 1u : 0u));
    CHECK(area(l.polygons) == Approx(in_void ? 84.0 : 100.0));
  }
  CHECK(stack_volume(stack) == Approx(mesh_volume(m)).epsilon(1e-9));
}

TEST_CASE("serial and parallel slicing are bitwise identical", "[engine][slicer]") {
  const TriangleMesh torus = make_torus(20.0, 6.0, 180, 90);
  SliceOptions opt = with_height(0.1);
  opt.policy = ExecutionPolicy::Seq;
  const LayerStack seq = slice_mesh(torus, opt);
  opt.policy = ExecutionPolicy::Par;
  const LayerStack par = slice_mesh(torus, opt);
  LayerStack one;
  {
    ThreadLimit limit(1);
    one = slice_mesh(torus, opt);
  }
  require_identical(seq, par);
  require_identical(seq, one);
  CHECK(stack_volume(seq) == Approx(mesh_volume(torus)).epsilon(0.005));
}

TEST_CASE("a child mesh is sliced at the parent's planes", "[engine][slicer]") {
  SliceOptions opt = with_height(0.3);
  opt.layers.first_layer_height_mm = 0.5;
  opt.direction = {0, 1, 0};
  const LayerStack parent = slice_mesh(make_box({0, 0, 0}, {20, 20, 20}), opt);
  const LayerStack child =
      slice_mesh_at_layers(make_cylinder(3.0, 10.0, 32, {10, 10, 5}), parent, opt);
  REQUIRE(child.layers.size() == parent.layers.size());
  std::size_t hit = 0;
  for (std::size_t i = 0; i < parent.layers.size(); ++i) {
    CHECK(child.layers[i].z_slice == parent.layers[i].z_slice);
    CHECK(child.layers[i].z_bottom == parent.layers[i].z_bottom);
    // Sliced along y, the cylinder (axis z, z in [5, 15]) gives rectangles 2·half-chord × 10.
    const double dy = parent.layers[i].z_slice - 10.0;
    if (std::fabs(dy) < 2.9) {
      ++hit;
      CHECK(area(child.layers[i].polygons) > 0.0);
    } else if (std::fabs(dy) > 3.0) {
      CHECK(child.layers[i].polygons.empty());
    }
  }
  CHECK(hit > 10);
  CHECK(stack_volume(child) ==
        Approx(ngon_area(32, 3.0) * 10.0).epsilon(0.01));
}

TEST_CASE("progress is reported and can cancel", "[engine][slicer]") {
  const TriangleMesh sphere = make_sphere(5.0, 16, 16);
  std::atomic<int> calls{0};
  slice_mesh(sphere, with_height(0.5), [&](std::string_view stage, double f) {
    CHECK(stage == "slice");
    CHECK(f > 0.0);
    CHECK(f <= 1.0);
    ++calls;
    return true;
  });
  CHECK(calls.load() == 20);
  CHECK_THROWS_AS(slice_mesh(sphere, with_height(0.5), [](std::string_view, double) {
                    return false;
                  }),
                  Cancelled);
}

TEST_CASE("real models: layer volume matches mesh volume within 0.5%", "[engine][slicer]") {
  std::size_t models = 0;
  for (const auto& entry : std::filesystem::directory_iterator(vgrade::test::model_path(""))) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".stl" && ext != ".obj") continue;
    ++models;
    INFO(entry.path().filename().string());
    const TriangleMesh mesh = io::read_mesh(entry.path());
    const LayerStack stack = slice_mesh(mesh, with_height(0.2));
    const double expected = std::fabs(mesh_volume(mesh));
    CHECK(stack_volume(stack) == Approx(expected).epsilon(0.005));
    CHECK(stack.report.open_loops_dropped == 0);
  }
  CHECK(models >= 8);
}

TEST_CASE("benchy: 240 layers, identical serial and parallel", "[engine][slicer]") {
  const TriangleMesh benchy = io::read_mesh(vgrade::test::model_path("benchy_80k.stl"));
  SliceOptions opt = with_height(0.2);
  opt.policy = ExecutionPolicy::Seq;
  const LayerStack seq = slice_mesh(benchy, opt);
  opt.policy = ExecutionPolicy::Par;
  const LayerStack par = slice_mesh(benchy, opt);
  REQUIRE(seq.layers.size() == 240);
  require_identical(seq, par);
  // The hull has holes (windows, the cabin) somewhere up the stack, and the chimney is hollow.
  std::size_t holes = 0;
  for (const Layer& l : seq.layers)
    for (const ExPolygon& p : l.polygons) holes += p.holes.size();
  CHECK(holes > 20);
  // A child at the parent's planes: the same mesh gives the same polygons.
  const LayerStack again = slice_mesh_at_layers(benchy, seq, opt);
  require_identical(seq, again);
}

TEST_CASE("face order and vertex order do not change the sections", "[engine][slicer]") {
  const TriangleMesh sphere = make_sphere(8.0, 20, 28, {1, 2, 0});
  TriangleMesh shuffled;
  // Fixed-seed permutations of vertices and faces; each face also rotated cyclically.
  std::mt19937 rng(12345);
  std::vector<std::uint32_t> vperm(sphere.vertices.size());
  std::iota(vperm.begin(), vperm.end(), 0u);
  std::shuffle(vperm.begin(), vperm.end(), rng);
  shuffled.vertices.resize(sphere.vertices.size());
  for (std::size_t v = 0; v < vperm.size(); ++v) shuffled.vertices[vperm[v]] = sphere.vertices[v];
  shuffled.faces = sphere.faces;
  std::shuffle(shuffled.faces.begin(), shuffled.faces.end(), rng);
  for (auto& f : shuffled.faces) {
    f = {vperm[f[0]], vperm[f[1]], vperm[f[2]]};
    std::rotate(f.begin(), f.begin() + static_cast<int>(rng() % 3), f.end());
  }
  const LayerStack a = slice_mesh(sphere, with_height(0.3));
  const LayerStack b = slice_mesh(shuffled, with_height(0.3));
  REQUIRE(a.layers.size() == b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    REQUIRE(a.layers[i].polygons.size() == b.layers[i].polygons.size());
    CHECK(area(a.layers[i].polygons) == Approx(area(b.layers[i].polygons)).epsilon(1e-12));
    for (std::size_t k = 0; k < a.layers[i].polygons.size(); ++k)
      CHECK(a.layers[i].polygons[k].contour.size() == b.layers[i].polygons[k].contour.size());
  }
}

TEST_CASE("a flipped face breaks chains that are then closed", "[engine][slicer]") {
  TriangleMesh cyl = make_cylinder(5.0, 4.0, 24);
  std::swap(cyl.faces[0][1], cyl.faces[0][2]);  // a side triangle, wrongly oriented
  const LayerStack stack = slice_mesh(cyl, with_height(0.5));
  for (const Layer& l : stack.layers) {
    REQUIRE(l.polygons.size() == 1);
    // Joining the broken chains end to start restores the flipped triangle's segment.
    CHECK(area(l.polygons) == Approx(ngon_area(24, 5.0)).epsilon(kAreaTol));
  }
  CHECK(stack.report.open_loops_closed > 0);
  CHECK(stack.report.open_loops_dropped == 0);
}

TEST_CASE("an unwelded triangle soup is rebuilt by closing gaps of zero", "[engine][slicer]") {
  const TriangleMesh welded = make_sphere(6.0, 16, 24);
  TriangleMesh soup;
  for (const auto& f : welded.faces) {
    const auto base = static_cast<std::uint32_t>(soup.vertices.size());
    for (std::uint32_t v : f) soup.vertices.push_back(welded.vertices[v]);
    soup.faces.push_back({base, base + 1, base + 2});
  }
  SliceOptions opt = with_height(0.4);
  opt.close_gap_mm = 1e-9;
  const LayerStack a = slice_mesh(welded, opt);
  const LayerStack b = slice_mesh(soup, opt);
  REQUIRE(a.layers.size() == b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i)
    CHECK(area(b.layers[i].polygons) == Approx(area(a.layers[i].polygons)).epsilon(kAreaTol));
  CHECK(b.report.open_loops_closed > 24 * a.layers.size() / 2);
  CHECK(b.report.open_loops_dropped == 0);
}

TEST_CASE("planes through horizontal faces cut just below them", "[engine][slicer]") {
  // Vertices on a plane count as above it: a plane at the bottom face misses the box, one at
  // the top face gets the full square (exactly its four corners, no duplicates).
  const TriangleMesh box = make_box({0, 0, 0}, {4, 3, 1});
  const std::vector<double> planes{0.0, 0.5, 1.0, 1.5};
  const PlaneSlices slices = slice_at_planes(box, planes, 0.0);
  REQUIRE(slices.polygons.size() == 4);
  CHECK(slices.polygons[0].empty());
  CHECK(area(slices.polygons[1]) == Approx(12.0));
  REQUIRE(slices.polygons[2].size() == 1);
  CHECK(slices.polygons[2][0].contour.size() == 4);
  CHECK(area(slices.polygons[2]) == Approx(12.0));
  CHECK(slices.polygons[3].empty());
  CHECK(slices.report.open_loops_closed == 0);
  const std::vector<double> unsorted{0.5, 0.2};
  CHECK_THROWS_AS(slice_at_planes(box, unsorted, 0.0), InternalError);
}
