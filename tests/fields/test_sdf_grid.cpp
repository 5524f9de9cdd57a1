#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/math/Proximity.h>

#include "core/error.hpp"
#include "fields/sdf_grid.hpp"
#include "fields/voxel_budget.hpp"
#include "fields_test_util.hpp"
#include "test_support.hpp"

using namespace vgrade;
using namespace vgrade::fields;

namespace {

TriangleMesh box_without_top(Vec3 lo, Vec3 hi) {
  TriangleMesh m = test::make_box(lo, hi);
  // make_box's faces 2 and 3 form the z = hi face.
  m.faces.erase(m.faces.begin() + 2, m.faces.begin() + 4);
  return m;
}

}  // namespace

TEST_CASE("topology counts defects", "[fields][sdf]") {
  const TriangleMesh closed = test::make_box({0, 0, 0}, {1, 1, 1});
  CHECK(analyze_topology(closed).closed());
  const auto open = analyze_topology(box_without_top({0, 0, 0}, {1, 1, 1}));
  CHECK(open.boundary_edges == 4);
  CHECK(open.non_manifold_edges == 0);
  TriangleMesh flipped = closed;
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  const auto f = analyze_topology(flipped);
  CHECK(f.inconsistent_edges == 3);
  CHECK(f.boundary_edges == 0);
  TriangleMesh fin = closed;
  fin.vertices.push_back({0.5, 0.5, 3.0});
  fin.faces.push_back({0, 1, static_cast<std::uint32_t>(fin.vertices.size() - 1)});
  const auto nm = analyze_topology(fin);
  CHECK(nm.non_manifold_edges == 1);
  CHECK(nm.boundary_edges == 2);
  CHECK(surface_area_mm2(closed) == Approx(6.0));
}

TEST_CASE("sphere SDF: sign, distance and unit gradient", "[fields][sdf]") {
  const double r = 10.0;
  const TriangleMesh sphere = test::make_sphere(r, 64, 128);
  SdfSettings st;
  st.voxel_mm = 0.25;
  SdfBuildReport rep;
  const SdfGrid g = build_sdf(sphere, st, "sphere", &rep);
  CHECK(rep.sign == SignMethod::FloodFill);
  CHECK(rep.topology.closed());
  CHECK(g.active_voxels() > 0);
  CHECK(g.memory_bytes() > 0);
  CHECK(g.exterior_band_mm() == Approx(0.75));

  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(-14.0, 14.0);
  // Faceting error of a 64x128 UV sphere is below r(1 - cos(pi/64)) ~ 0.012 mm.
  const double facet = 0.02;
  auto acc = g.accessor();
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    const double exact = length(p) - r;
    if (std::fabs(exact) < st.voxel_mm + facet) continue;
    ++checked;
    const double d = acc.sample(p);
    INFO("p = " << p.x << " " << p.y << " " << p.z << " exact " << exact << " d " << d);
    REQUIRE((d < 0) == (exact < 0));
    if (std::fabs(exact) < 0.5) {
      CHECK(d == Approx(exact).margin(0.05));
    } else {
      // Outside the band: |d| is the band width, sign kept.
      CHECK(std::fabs(d) <= 0.75 + 1e-6);
    }
    CHECK(d == Approx(g.sample_uncached(p)).margin(1e-6));
  }
  CHECK(checked > 1500);

  // |grad| ~ 1 within the band (one voxel in from the band edge).
  std::uniform_real_distribution<double> shell(-0.4, 0.4);
  std::uniform_real_distribution<double> ang(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> cz(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const double z = cz(rng), a = ang(rng), s = std::sqrt(1 - z * z);
    const Vec3 n{s * std::cos(a), s * std::sin(a), z};
    const Vec3 p = n * (r + shell(rng));
    const Vec3 grad = acc.gradient(p);
    CHECK(length(grad) == Approx(1.0).margin(0.1));
    CHECK(dot(normalized(grad), n) > 0.99);
  }
}

TEST_CASE("batch sampling equals single sampling", "[fields][sdf]") {
  const TriangleMesh sphere = test::make_sphere(5.0, 32, 64);
  SdfSettings st;
  st.voxel_mm = 0.2;
  const SdfGrid g = build_sdf(sphere, st, "s");
  std::vector<Vec3> pts;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (int i = 0; i < 20000; ++i) pts.push_back({u(rng), u(rng), u(rng)});
  std::vector<double> batch(pts.size());
  g.sample(pts, batch);
  for (std::size_t i = 0; i < pts.size(); i += 97) CHECK(batch[i] == g.sample(pts[i]));
  for (std::size_t i = 0; i < pts.size(); i += 97)
    CHECK(batch[i] == Approx(g.sample_uncached(pts[i])).margin(1e-6));
}

TEST_CASE("benchy SDF sign agrees with ray parity", "[fields][sdf][benchy]") {
  const TriangleMesh benchy = test::load_binary_stl(test::model_path("benchy_80k.stl").string());
  REQUIRE(benchy.faces.size() == 80000);
  SdfSettings st;
  st.voxel_mm = 0.5;
  SdfBuildReport rep;
  const SdfGrid g = build_sdf(benchy, st, "benchy", &rep);
  BBox3 box = benchy.bbox();
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> ux(box.min.x - 2, box.max.x + 2);
  std::uniform_real_distribution<double> uy(box.min.y - 2, box.max.y + 2);
  std::uniform_real_distribution<double> uz(box.min.z - 2, box.max.z + 2);
  auto acc = g.accessor();
  const test::RayParityOracle parity(benchy);
  const test::NearSurfaceOracle near(benchy, st.voxel_mm);
  int checked = 0, inside = 0, disagree = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p{ux(rng), uy(rng), uz(rng)};
    if (near.near(p)) continue;
    ++checked;
    const bool in_ray = parity.inside(p);
    inside += in_ray;
    const bool in_sdf = acc.sample(p) < 0;
    if (in_ray != in_sdf) {
      ++disagree;
      UNSCOPED_INFO("disagree at " << p.x << " " << p.y << " " << p.z << " d " << acc.sample(p));
    }
  }
  INFO("checked " << checked << " inside " << inside << " topology boundary "
                  << rep.topology.boundary_edges);
  CHECK(checked > 500);
  CHECK(inside > 20);
  CHECK(disagree == 0);
}

TEST_CASE("open box keeps the right sign away from the hole", "[fields][sdf]") {
  const TriangleMesh open = box_without_top({0, 0, 0}, {10, 10, 10});
  SdfSettings st;
  st.voxel_mm = 0.25;
  st.exterior_band_voxels = 4;
  st.interior_band_voxels = 4;
  SdfBuildReport rep;
  const SdfGrid g = build_sdf(open, st, "cup", &rep);
  CHECK(rep.sign == SignMethod::RayVote);
  CHECK(rep.topology.boundary_edges == 4);
  REQUIRE(!rep.warnings.empty());
  CHECK(rep.warnings[0].find("cup") != std::string::npos);
  auto acc = g.accessor();
  // Near the walls and floor, inside and outside; distances are exact for planes.
  CHECK(acc.sample({5, 5, 0.5}) == Approx(-0.5).margin(0.02));
  CHECK(acc.sample({0.5, 5, 5}) == Approx(-0.5).margin(0.02));
  CHECK(acc.sample({5, 9.3, 3}) == Approx(-0.7).margin(0.02));
  CHECK(acc.sample({5, 5, -0.5}) == Approx(0.5).margin(0.02));
  CHECK(acc.sample({-0.6, 5, 5}) == Approx(0.6).margin(0.02));
  CHECK(acc.sample({10.4, 2, 2}) == Approx(0.4).margin(0.02));
  // Far inside (beyond the band) and far outside: clamped, sign right.
  CHECK(acc.sample({5, 5, 5}) < 0);
  CHECK(acc.sample({5, 5, -5}) > 0);
  CHECK(acc.sample({20, 20, 20}) > 0);
  // Sign over a grid of points away from the hole (z < 8) and away from the walls.
  int wrong = 0, n = 0;
  for (double x = -1.8; x <= 11.8; x += 0.7)
    for (double y = -1.8; y <= 11.8; y += 0.7)
      for (double z = -1.8; z <= 8.0; z += 0.7) {
        const bool in = x > 0 && x < 10 && y > 0 && y < 10 && z > 0;
        const double wall = std::min({std::fabs(x), std::fabs(10 - x), std::fabs(y),
                                      std::fabs(10 - y), std::fabs(z)});
        if (wall < 0.3) continue;
        ++n;
        wrong += (acc.sample({x, y, z}) < 0) != in;
      }
  CHECK(n > 1000);
  CHECK(wrong == 0);
}

TEST_CASE("filled interior gives deep distances", "[fields][sdf]") {
  const TriangleMesh box = test::make_box({0, 0, 0}, {10, 10, 10});
  SdfSettings st;
  st.voxel_mm = 0.25;
  st.fill_interior = true;
  SdfBuildReport rep;
  const SdfGrid g = build_sdf(box, st, "box", &rep);
  CHECK(rep.interior_filled);
  CHECK(g.sample({5, 5, 5}) == Approx(-5.0).margin(0.05));
  CHECK(g.sample({3, 5, 5}) == Approx(-3.0).margin(0.05));
  st.fill_interior = false;
  const SdfGrid nb = build_sdf(box, st, "box", &rep);
  CHECK(nb.sample({5, 5, 5}) == Approx(-0.75).margin(1e-6));
  CHECK(nb.sample({30, 5, 5}) == Approx(0.75).margin(1e-6));
}

TEST_CASE("voxel budget is checked before building", "[fields][sdf]") {
  const TriangleMesh box = test::make_box({0, 0, 0}, {20, 20, 20});
  SdfSettings st;
  st.voxel_mm = 0.01;  // 2400 mm² · 6 voxels / 1e-4 mm² = 1.4e8 voxels
  VoxelBudget budget;
  budget.max_voxels = 1'000'000;
  try {
    build_sdf(box, st, "big_box", nullptr, {}, budget);
    FAIL("expected InputError");
  } catch (const InputError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(msg.find("big_box") != std::string::npos);
    CHECK(msg.find("try voxel_mm") != std::string::npos);
    // The suggestion must fit the budget.
    const auto pos = msg.find("try voxel_mm ") + 13;
    const double suggested = std::stod(msg.substr(pos));
    CHECK(suggested > 0.01);
    const auto est = estimate_sdf_cost(surface_area_mm2(box), box.bbox(), suggested, 3, 3, false);
    CHECK(est.voxels <= budget.max_voxels);
    st.voxel_mm = suggested;
    SdfBuildReport rep;
    const SdfGrid g = build_sdf(box, st, "big_box", &rep, {}, budget);
    CHECK(g.active_voxels() <= budget.max_voxels);
  }
}

TEST_CASE("progress can cancel a build", "[fields][sdf]") {
  const TriangleMesh sphere = test::make_sphere(5.0, 16, 32);
  SdfSettings st;
  st.voxel_mm = 0.1;
  ProgressFn stop = [](std::string_view, double) { return false; };
  CHECK_THROWS_AS(build_sdf(sphere, st, "s", nullptr, stop), Cancelled);
  CHECK_THROWS_AS(build_sdf(TriangleMesh{}, st, "empty"), InputError);
  st.voxel_mm = 0.0;
  CHECK_THROWS_AS(build_sdf(sphere, st, "s"), InputError);
}

TEST_CASE("benchy with holes: ray-vote sign matches the closed mesh away from the holes",
          "[fields][sdf][benchy]") {
  const TriangleMesh benchy = test::load_binary_stl(test::model_path("benchy_80k.stl").string());
  SdfSettings st;
  st.voxel_mm = 0.5;
  const SdfGrid closed = build_sdf(benchy, st, "benchy");
  TriangleMesh holed = benchy;
  std::mt19937 rng(77);
  std::vector<Vec3> hole_centres;
  for (int i = 0; i < 20; ++i) {
    std::uniform_int_distribution<std::size_t> pick(0, holed.faces.size() - 1);
    const std::size_t f = pick(rng);
    const auto& tri = holed.faces[f];
    hole_centres.push_back((holed.vertices[tri[0]] + holed.vertices[tri[1]] +
                            holed.vertices[tri[2]]) * (1.0 / 3.0));
    holed.faces.erase(holed.faces.begin() + static_cast<std::ptrdiff_t>(f));
  }
  SdfBuildReport rep;
  const SdfGrid open = build_sdf(holed, st, "holed", &rep);
  CHECK(rep.sign == SignMethod::RayVote);
  CHECK(rep.topology.boundary_edges >= 20 * 3 - 10);
  auto a = closed.accessor();
  auto b = open.accessor();
  const BBox3 box = benchy.bbox();
  std::uniform_real_distribution<double> ux(box.min.x, box.max.x), uy(box.min.y, box.max.y),
      uz(box.min.z, box.max.z);
  int checked = 0, wrong = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p{ux(rng), uy(rng), uz(rng)};
    const double d = a.sample(p);
    if (std::fabs(d) < 1.0) continue;  // band points and far (clamped) points
    bool near_hole = false;
    for (const Vec3& c : hole_centres) near_hole |= length(p - c) < 3.0;
    if (near_hole) continue;
    ++checked;
    wrong += (b.sample(p) < 0) != (d < 0);
  }
  INFO("checked " << checked);
  CHECK(checked > 100);
  CHECK(wrong == 0);
}

TEST_CASE("a grid file reads back the same grid and report; a bad file is no grid",
          "[fields][sdf][grid-file]") {
  const auto dir = test::scratch_dir("grid_file");
  for (const bool open : {false, true}) {
    INFO((open ? "open box (ray vote, with a warning)" : "closed box"));
    const TriangleMesh mesh = open ? box_without_top({0, 0, 0}, {6, 4, 3})
                                   : test::make_box({0, 0, 0}, {6, 4, 3});
    SdfSettings st;
    st.voxel_mm = 0.25;
    st.interior_band_voxels = 5;
    SdfBuildReport built;
    const SdfGrid grid = build_sdf(mesh, st, "box", &built);
    const auto path = dir / (open ? "open.vgrid" : "closed.vgrid");
    write_sdf_file(grid, built, path);
    SdfBuildReport read;
    // The nearest triangles index the mesh: without it, or with another, the file is no grid.
    CHECK_FALSE(read_sdf_file(path, &read));
    const TriangleMesh other = test::make_box({0, 0, 0}, {1, 1, 1});  // 12 faces, like mesh
    CHECK_FALSE(read_sdf_file(path, &read, &other));
    const std::optional<SdfGrid> again = read_sdf_file(path, &read, &mesh);
    REQUIRE(again);
    CHECK(again->has_nearest_triangles());
    CHECK(again->name() == "box");
    CHECK(again->voxel_mm() == grid.voxel_mm());
    CHECK(again->active_voxels() == grid.active_voxels());
    CHECK(again->exterior_band_mm() == grid.exterior_band_mm());
    CHECK(again->interior_band_mm() == grid.interior_band_mm());
    CHECK(read.mesh == built.mesh);
    CHECK(read.sign == built.sign);
    CHECK(read.warnings == built.warnings);
    CHECK(read.topology.boundary_edges == built.topology.boundary_edges);
    CHECK(read.topology.triangles == built.topology.triangles);
    CHECK(read.estimated_voxels == built.estimated_voxels);
    CHECK(read.active_voxels == built.active_voxels);
    CHECK(open == !read.warnings.empty());
    // Bit for bit: every sample the same.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 7.0);
    auto a = again->accessor(), b = grid.accessor();
    for (int i = 0; i < 2000; ++i) {
      const Vec3 p{u(rng), u(rng) * 0.7, u(rng) * 0.5};
      REQUIRE(again->sample(p) == grid.sample(p));
      REQUIRE(a.distance(p) == b.distance(p));
    }
  }
  // Missing, truncated or foreign files are no grid, never an error.
  CHECK_FALSE(read_sdf_file(dir / "missing.vgrid", nullptr));
  std::ifstream in(dir / "closed.vgrid", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto write = [](const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
  };
  write(dir / "truncated.vgrid", bytes.substr(0, bytes.size() / 2));
  CHECK_FALSE(read_sdf_file(dir / "truncated.vgrid", nullptr));
  std::string flipped = bytes;
  flipped[flipped.size() - 10] ^= 0x20;  // one bit of the payload
  write(dir / "flipped.vgrid", flipped);
  CHECK_FALSE(read_sdf_file(dir / "flipped.vgrid", nullptr));
  write(dir / "text.vgrid", "not a grid");
  CHECK_FALSE(read_sdf_file(dir / "text.vgrid", nullptr));
  CHECK_FALSE(read_sdf_file(dir, nullptr));  // a folder
  {
    // A VDB file of someone else's: a float grid without our format tag.
    openvdb::initialize();
    openvdb::FloatGrid::Ptr foreign = openvdb::FloatGrid::create(1.0f);
    foreign->tree().setValue(openvdb::Coord(1, 2, 3), 0.5f);
    openvdb::io::File f((dir / "foreign.vdb").string());
    f.write(openvdb::GridCPtrVec{foreign});
    f.close();
    CHECK_FALSE(read_sdf_file(dir / "foreign.vdb", nullptr));
  }
  // An unwritable place is an InputError naming it, and leaves nothing behind.
  SdfBuildReport rep;
  const SdfGrid g = build_sdf(test::make_box({0, 0, 0}, {1, 1, 1}), SdfSettings{}, "b", &rep);
  CHECK_THROWS_AS(write_sdf_file(g, rep, dir / "no-such-folder" / "g.vgrid"), InputError);
}

TEST_CASE("distances from the nearest triangles are exact where trilinear ones are not",
          "[fields][sdf][benchy]") {
  const TriangleMesh benchy = test::load_binary_stl(test::model_path("benchy_80k.stl").string());
  SdfSettings st;
  st.voxel_mm = 0.4;
  st.interior_band_voxels = 6;  // a 2 mm ramp's band
  const SdfGrid g = build_sdf(benchy, st, "benchy");
  REQUIRE(g.has_nearest_triangles());
  SdfSettings tri = st;
  tri.exact_distances = false;
  const SdfGrid t = build_sdf(benchy, tri, "benchy");
  CHECK_FALSE(t.has_nearest_triangles());

  // Points up to 1.6 mm off random surface points, against the distance to every triangle.
  std::mt19937 rng(1215);
  std::uniform_int_distribution<std::size_t> face(0, benchy.faces.size() - 1);
  std::uniform_real_distribution<double> u(0.0, 1.0), off(-1.6, 1.6);
  auto ga = g.accessor(), ta = t.accessor();
  int n = 0, exact = 0, close = 0, trilinear_off = 0;
  double worst = 0.0;
  for (int i = 0; i < 300; ++i) {
    const auto& f = benchy.faces[face(rng)];
    const Vec3 a = benchy.vertices[f[0]], b = benchy.vertices[f[1]], c = benchy.vertices[f[2]];
    double s = u(rng), r = u(rng);
    if (s + r > 1.0) s = 1.0 - s, r = 1.0 - r;
    const Vec3 nrm = normalized(cross(b - a, c - a));
    const Vec3 p = a + (b - a) * s + (c - a) * r + nrm * off(rng);
    double best = INFINITY;
    for (const auto& q : benchy.faces) {
      openvdb::Vec3d uvw;
      const auto V = [&](std::uint32_t k) {
        const Vec3 v = benchy.vertices[k];
        return openvdb::Vec3d(v.x, v.y, v.z);
      };
      const openvdb::Vec3d pp(p.x, p.y, p.z);
      const openvdb::Vec3d cp =
          openvdb::math::closestPointOnTriangleToPoint(V(q[0]), V(q[1]), V(q[2]), pp, uvw);
      best = std::min(best, (cp - pp).length());
    }
    if (best > 2.0 - 2 * st.voxel_mm || best > 1.2 - st.voxel_mm) continue;  // inside both bands
    const double d = ga.distance(p), dt = ta.distance(p);
    CHECK(dt == ta.sample(p));  // without nearest triangles, distance is trilinear
    if (std::fabs(d) < 0.05) continue;  // the sign right at the surface is the grid's
    ++n;
    CHECK((d < 0) == (ga.sample(p) < 0));
    const double e = std::fabs(std::fabs(d) - best);
    worst = std::max(worst, e);
    if (e <= 1e-6) ++exact;
    if (e <= 0.01) ++close;
    if (std::fabs(std::fabs(dt) - best) > 0.05) ++trilinear_off;
  }
  INFO("points " << n << ", exact " << exact << ", within 0.01 mm " << close
                 << ", trilinear over 0.05 mm off " << trilinear_off << ", worst " << worst);
  REQUIRE(n > 150);
  CHECK(exact >= n * 9 / 10);    // 162 of 171 when written
  CHECK(close >= n * 98 / 100);  // 170 of 171
  CHECK(worst <= 0.05);
  CHECK(trilinear_off >= n / 20);  // what the nearest triangles mend (about 11 %)
}
