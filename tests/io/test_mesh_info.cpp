// io::analyze_mesh on meshes with known answers and on the shared models, and `vgrade info`.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "core/error.hpp"
#include "io/mesh_info.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "test_support.hpp"

using vgrade::TriangleMesh;
using vgrade::Vec3;
using vgrade::io::analyze_mesh;
using vgrade::io::MeshInfo;

namespace {

TriangleMesh merged(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh m = a;
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) m.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  return m;
}

void flip(std::array<std::uint32_t, 3>& f) { std::swap(f[1], f[2]); }

}  // namespace

TEST_CASE("box: exact volume and area, closed, one part", "[io][mesh_info]") {
  const MeshInfo info = analyze_mesh(vgrade::test::make_box({1, 2, 3}, {4, 7, 11}));
  CHECK(info.triangles == 12);
  CHECK(info.vertices == 8);
  CHECK(info.edges == 18);
  CHECK(info.volume_mm3 == 3.0 * 5.0 * 8.0);
  CHECK(info.area_mm2 == 2.0 * (15.0 + 24.0 + 40.0));
  CHECK(info.components == 1);
  CHECK(info.boundary_edges == 0);
  CHECK(info.non_manifold_edges == 0);
  CHECK(info.inconsistent_edges == 0);
  CHECK(info.degenerate_faces == 0);
  CHECK(info.watertight);
  CHECK(!info.inverted);
  CHECK(info.clean());
  CHECK(info.bbox.min == Vec3{1, 2, 3});
  CHECK(info.bbox.max == Vec3{4, 7, 11});
  CHECK(vgrade::io::describe_problems(info).empty());
}

TEST_CASE("open box: a missing side leaves 4 boundary edges", "[io][mesh_info]") {
  TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {10, 10, 10});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);  // the z = 0 side
  const MeshInfo info = analyze_mesh(box);
  CHECK(info.boundary_edges == 4);
  CHECK(info.non_manifold_edges == 0);
  CHECK(!info.watertight);
  CHECK(info.components == 1);
  const auto problems = vgrade::io::describe_problems(info);
  REQUIRE(problems.size() == 1);
  CHECK(problems[0].find("4 boundary edges") != std::string::npos);

  // Removing a triangle away from the hole opens its 3 edges; removing one on the hole's rim
  // (y = 0 side, edge 0-1 on the rim) closes that edge and opens its other two.
  TriangleMesh away = box;
  away.faces.erase(away.faces.begin());  // {4, 5, 6} on the z = 10 side
  CHECK(analyze_mesh(away).boundary_edges == 4 + 3);
  TriangleMesh rim = box;
  rim.faces.erase(rim.faces.begin() + 2);  // {0, 1, 4}
  CHECK(analyze_mesh(rim).boundary_edges == 4 - 1 + 2);
}

TEST_CASE("orientation: one flipped face, all flipped", "[io][mesh_info]") {
  TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {2, 3, 4});
  TriangleMesh one = box;
  flip(one.faces[5]);
  const MeshInfo a = analyze_mesh(one);
  CHECK(a.inconsistent_edges == 3);
  CHECK(a.watertight);  // topologically closed, just badly oriented
  CHECK(!a.clean());

  TriangleMesh all = box;
  for (auto& f : all.faces) flip(f);
  const MeshInfo b = analyze_mesh(all);
  CHECK(b.inconsistent_edges == 0);
  CHECK(b.volume_mm3 == -24.0);
  CHECK(b.inverted);
  const auto problems = vgrade::io::describe_problems(b);
  REQUIRE(problems.size() == 1);
  CHECK(problems[0].find("inverted") != std::string::npos);
}

TEST_CASE("non-manifold edge: a fin on a box edge", "[io][mesh_info]") {
  TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {1, 1, 1});
  // Vertices 0 (0,0,0) and 1 (1,0,0) share an edge of the box; add a fin on it.
  box.vertices.push_back({0.5, -1.0, -1.0});
  box.faces.push_back({0, 1, 8});
  const MeshInfo info = analyze_mesh(box);
  CHECK(info.non_manifold_edges == 1);
  CHECK(info.boundary_edges == 2);
  CHECK(!info.watertight);
  CHECK(info.components == 1);
}

TEST_CASE("components count edge-connected parts", "[io][mesh_info]") {
  const TriangleMesh a = vgrade::test::make_box({0, 0, 0}, {1, 1, 1});
  const TriangleMesh b = vgrade::test::make_box({3, 0, 0}, {4, 1, 1});
  CHECK(analyze_mesh(merged(a, b)).components == 2);
  CHECK(analyze_mesh(merged(a, b)).volume_mm3 == 2.0);

  // Two boxes that touch at one vertex only stay two components.
  TriangleMesh touching = merged(a, vgrade::test::make_box({1, 1, 1}, {2, 2, 2}));
  // Weld the second box's corner (1,1,1) onto the first box's vertex 7.
  for (auto& f : touching.faces)
    for (auto& v : f)
      if (v == 8) v = 7;
  const MeshInfo t = analyze_mesh(touching);
  CHECK(t.components == 2);
  CHECK(t.watertight);  // vertex-pinched but every edge has two faces

  const TriangleMesh torus = vgrade::test::make_torus(10.0, 3.0, 48, 24);
  const MeshInfo ti = analyze_mesh(torus);
  CHECK(ti.components == 1);
  CHECK(ti.watertight);
  // Euler characteristic of a torus is 0.
  CHECK(static_cast<long>(ti.vertices) - static_cast<long>(ti.edges) +
            static_cast<long>(ti.triangles) ==
        0);
}

TEST_CASE("degenerate faces: repeated corner and zero area", "[io][mesh_info]") {
  TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {1, 1, 1});
  const MeshInfo clean = analyze_mesh(box);
  box.vertices.push_back({0.5, 0.0, 0.0});  // on the edge 0-1: collinear
  box.faces.push_back({0, 0, 3});           // repeated corner
  box.faces.push_back({0, 8, 1});           // zero area
  const MeshInfo info = analyze_mesh(box);
  CHECK(info.degenerate_faces == 2);
  CHECK(info.area_mm2 == clean.area_mm2);
  CHECK(info.volume_mm3 == clean.volume_mm3);
  // The sliver lies along box edge 0-1, which now has three faces.
  CHECK(info.non_manifold_edges == 1);
  CHECK(info.components == 1);
  CHECK(!info.clean());
}

TEST_CASE("volume and area: analytic shapes, translation and face order", "[io][mesh_info]") {
  const double r = 5.0, h = 12.0;
  const int n = 64;
  const TriangleMesh cyl = vgrade::test::make_cylinder(r, h, n, {3.0, -2.0, 1.0});
  const MeshInfo info = analyze_mesh(cyl);
  // Prism over a regular n-gon: exact polygon area times height.
  const double ngon = 0.5 * n * r * r * std::sin(2.0 * M_PI / n);
  CHECK(info.volume_mm3 == Approx(ngon * h).epsilon(1e-12));
  const double side = 2.0 * r * std::sin(M_PI / n);
  CHECK(info.area_mm2 == Approx(2.0 * ngon + n * side * h).epsilon(1e-12));
  CHECK(info.volume_mm3 == Approx(vgrade::test::mesh_volume(cyl)).epsilon(1e-12));
  CHECK(info.watertight);

  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> offset(-5000.0, 5000.0);
  const TriangleMesh sphere = vgrade::test::make_sphere(8.0, 16, 24);
  const MeshInfo base = analyze_mesh(sphere);
  CHECK(base.volume_mm3 == Approx(4.0 / 3.0 * M_PI * 512.0).epsilon(0.03));
  for (int trial = 0; trial < 5; ++trial) {
    TriangleMesh moved = sphere;
    const Vec3 d{offset(rng), offset(rng), offset(rng)};
    for (Vec3& v : moved.vertices) v = v + d;
    std::shuffle(moved.faces.begin(), moved.faces.end(), rng);
    const MeshInfo m = analyze_mesh(moved);
    CHECK(m.volume_mm3 == Approx(base.volume_mm3).epsilon(1e-9));
    CHECK(m.area_mm2 == Approx(base.area_mm2).epsilon(1e-9));
    CHECK(m.edges == base.edges);
    CHECK(m.components == 1);
    CHECK(m.watertight);
    CHECK(m.inconsistent_edges == 0);
  }
}

TEST_CASE("empty mesh and bad indices", "[io][mesh_info]") {
  const MeshInfo empty = analyze_mesh(TriangleMesh{});
  CHECK(empty.triangles == 0);
  CHECK(!empty.watertight);
  CHECK(empty.bbox.empty());
  CHECK(!vgrade::io::describe_problems(empty).empty());

  TriangleMesh bad = vgrade::test::make_box({0, 0, 0}, {1, 1, 1});
  bad.faces.push_back({0, 1, 99});
  CHECK_THROWS_AS(analyze_mesh(bad), vgrade::InternalError);
}

TEST_CASE("shared models match SOURCES.md", "[io][mesh_info]") {
  struct Expect {
    const char* name;
    std::size_t triangles;
    std::size_t components;
    Vec3 size_mm;
    double size_tol_mm;  // half a unit of the last digit SOURCES.md gives
  };
  const Expect models[] = {
      {"box_20mm_cube.obj", 12, 1, {20, 20, 20}, 0.5},
      {"thinwall_two_hollow_squares.obj", 96, 2, {68.7, 10.7, 2.8}, 0.05},
      {"box_thinwall_40x40x30_w1.2.stl", 28, 1, {40, 40, 30}, 0.5},
      {"benchy_80k.stl", 80000, 1, {60, 31, 48}, 0.5},
      {"oak_leaf.stl", 2896, 2, {40, 42, 1}, 0.5},
      {"oak_leaf_solid.stl", 1996, 1, {39.8, 41.9, 1}, 0.05},
      {"maple_leaf.stl", 96, 1, {40, 36.6, 1}, 0.05},
      {"logo_PLA_recycling_symbol.stl", 1244, 6, {23.1, 29.5, 0.4}, 0.05},
  };
  for (const Expect& e : models) {
    INFO(e.name);
    const TriangleMesh mesh = vgrade::io::read_mesh(vgrade::test::model_path(e.name));
    const MeshInfo info = analyze_mesh(mesh);
    CHECK(info.triangles == e.triangles);
    CHECK(info.components == e.components);
    CHECK(info.watertight);
    CHECK(info.boundary_edges == 0);
    CHECK(info.non_manifold_edges == 0);
    CHECK(info.inconsistent_edges == 0);  // "consistently oriented"
    CHECK(info.volume_mm3 > 0.0);
    const Vec3 size = info.bbox.size();
    CHECK(std::fabs(size.x - e.size_mm.x) <= e.size_tol_mm + 1e-9);
    CHECK(std::fabs(size.y - e.size_mm.y) <= e.size_tol_mm + 1e-9);
    CHECK(std::fabs(size.z - e.size_mm.z) <= e.size_tol_mm + 1e-9);
    // A closed mesh of V vertices, E edges, F faces: 3F = 2E.
    CHECK(3 * info.triangles == 2 * info.edges);
  }
  // The 20 mm cube: exactly 8000 mm³ and 2400 mm².
  const MeshInfo cube =
      analyze_mesh(vgrade::io::read_mesh(vgrade::test::model_path("box_20mm_cube.obj")));
  CHECK(cube.volume_mm3 == 8000.0);
  CHECK(cube.area_mm2 == 2400.0);
  // The logo sits at z 0.5 .. 0.9.
  const MeshInfo logo = analyze_mesh(
      vgrade::io::read_mesh(vgrade::test::model_path("logo_PLA_recycling_symbol.stl")));
  CHECK(logo.bbox.min.z == Approx(0.5).margin(1e-6));
  CHECK(logo.bbox.max.z == Approx(0.9).margin(1e-6));
}

// ---------------------------------------------------------------------------------------------
// vgrade info

namespace {
using vgrade::test::quoted;

// stdout and stderr arrive together; the JSON object is printed (and flushed) first.
nlohmann::json leading_json(const std::string& output) {
  const std::size_t end = output.find("\n}");
  REQUIRE(end != std::string::npos);
  return nlohmann::json::parse(output.substr(0, end + 2));
}
}  // namespace

TEST_CASE("vgrade info --json on the 20 mm cube", "[io][mesh_info][cli]") {
  const auto result = vgrade::test::run_vgrade(
      "info --json " + quoted(vgrade::test::model_path("box_20mm_cube.obj")));
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(result.output);  // nothing but JSON
  CHECK(j.at("triangles") == 12);
  CHECK(j.at("vertices") == 8);
  CHECK(j.at("volume_mm3").get<double>() == 8000.0);
  CHECK(j.at("area_mm2").get<double>() == 2400.0);
  CHECK(j.at("components") == 1);
  CHECK(j.at("boundary_edges") == 0);
  CHECK(j.at("non_manifold_edges") == 0);
  CHECK(j.at("degenerate_faces") == 0);
  CHECK(j.at("inconsistent_edges") == 0);
  CHECK(j.at("watertight") == true);
  CHECK(j.at("format") == "obj");
  CHECK(j.at("warnings").empty());
  CHECK(j.at("bbox_max")[0].get<double>() - j.at("bbox_min")[0].get<double>() == 20.0);
}

TEST_CASE("vgrade info on an open mesh warns with counts and succeeds", "[io][mesh_info][cli]") {
  const auto dir = vgrade::test::scratch_dir("info-open");
  TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {10, 10, 10});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);
  vgrade::io::write_binary_stl(dir / "open.stl", box);

  const auto json = vgrade::test::run_vgrade("info --json " + quoted(dir / "open.stl"));
  INFO(json.output);
  CHECK(json.exit_code == 0);
  const nlohmann::json j = leading_json(json.output);
  CHECK(j.at("boundary_edges") == 4);
  CHECK(j.at("watertight") == false);
  CHECK(j.at("format") == "stl-binary");
  REQUIRE(j.at("warnings").size() == 1);
  CHECK(json.output.find("warning") != std::string::npos);

  const auto text = vgrade::test::run_vgrade("info " + quoted(dir / "open.stl"));
  CHECK(text.exit_code == 0);
  CHECK(text.output.find("4 boundary edges") != std::string::npos);
  CHECK(text.output.find("watertight:         no") != std::string::npos);
}

TEST_CASE("vgrade info on bad files exits 2 and names the file", "[io][mesh_info][cli]") {
  const auto dir = vgrade::test::source_path("tests/bad_inputs");
  for (const char* name : {"truncated.stl", "nan.obj", "garbage.ply", "empty.stl",
                           "unknown_extension.xyz", "does_not_exist.stl"}) {
    const auto result = vgrade::test::run_vgrade("info " + quoted(dir / name));
    INFO(result.output);
    CHECK(result.exit_code == 2);
    CHECK(result.output.find(name) != std::string::npos);
  }
  const auto missing_arg = vgrade::test::run_vgrade("info");
  CHECK(missing_arg.exit_code == 2);
}

TEST_CASE("vgrade info --help documents the command", "[io][mesh_info][cli]") {
  const auto result = vgrade::test::run_vgrade("info --help");
  CHECK(result.exit_code == 0);
  CHECK(result.output.find("--json") != std::string::npos);
  CHECK(result.output.find("watertight") != std::string::npos);
}
