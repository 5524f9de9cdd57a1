// io::read_mesh and io::write_binary_stl: every format round trip, welding, format detection
// and every malformed file in tests/bad_inputs/.
#include <catch2/catch.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "core/error.hpp"
#include "core/atomic_file.hpp"
#include "io/mesh_info.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "test_support.hpp"

using vgrade::InputError;
using vgrade::TriangleMesh;
using vgrade::Vec3;
namespace fs = std::filesystem;

namespace {

// Shortest round-trip text for a double, so text formats carry coordinates exactly.
std::string num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string obj_text(const TriangleMesh& m) {
  std::string s = "# test mesh\no test\n";
  for (const Vec3& v : m.vertices) s += "v " + num(v.x) + " " + num(v.y) + " " + num(v.z) + "\n";
  s += "vn 0 0 1\n";
  for (const auto& f : m.faces)
    s += "f " + std::to_string(f[0] + 1) + "//1 " + std::to_string(f[1] + 1) + "//1 " +
         std::to_string(f[2] + 1) + "//1\n";
  return s;
}

std::string off_text(const TriangleMesh& m) {
  std::string s = "OFF\n# comment\n" + std::to_string(m.vertices.size()) + " " +
                  std::to_string(m.faces.size()) + " 0\n";
  for (const Vec3& v : m.vertices) s += num(v.x) + " " + num(v.y) + " " + num(v.z) + "\n";
  for (const auto& f : m.faces)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  return s;
}

std::string ascii_stl_text(const TriangleMesh& m) {
  std::string s = "solid test\n";
  for (const auto& f : m.faces) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (auto i : f) {
      const Vec3& v = m.vertices[i];
      s += "      vertex " + num(v.x) + " " + num(v.y) + " " + num(v.z) + "\n";
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid test\n";
}

std::string ply_ascii_text(const TriangleMesh& m) {
  std::string s =
      "ply\nformat ascii 1.0\ncomment test\nelement vertex " + std::to_string(m.vertices.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
      std::to_string(m.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& v : m.vertices) s += num(v.x) + " " + num(v.y) + " " + num(v.z) + "\n";
  for (const auto& f : m.faces)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  return s;
}

std::string ply_binary_text(const TriangleMesh& m) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(m.vertices.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
      std::to_string(m.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  auto put = [&s](const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); };
  for (const Vec3& v : m.vertices) {
    const float xyz[3] = {static_cast<float>(v.x), static_cast<float>(v.y),
                          static_cast<float>(v.z)};
    put(xyz, sizeof xyz);
  }
  for (const auto& f : m.faces) {
    const unsigned char n = 3;
    const std::int32_t idx[3] = {static_cast<std::int32_t>(f[0]), static_cast<std::int32_t>(f[1]),
                                 static_cast<std::int32_t>(f[2])};
    put(&n, 1);
    put(idx, sizeof idx);
  }
  return s;
}

// Face i, corner k of `a` sits where face i, corner k of `b` sits (within `tol` mm): the same
// triangles in the same order, whatever the vertex numbering.
void require_same_geometry(const TriangleMesh& a, const TriangleMesh& b, double tol) {
  REQUIRE(a.faces.size() == b.faces.size());
  for (std::size_t i = 0; i < a.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = a.vertices[a.faces[i][k]];
      const Vec3 q = b.vertices[b.faces[i][k]];
      INFO("face " << i << " corner " << k);
      REQUIRE(std::fabs(p.x - q.x) <= tol);
      REQUIRE(std::fabs(p.y - q.y) <= tol);
      REQUIRE(std::fabs(p.z - q.z) <= tol);
    }
}

// A sphere off the origin with irregular coordinates (not representable exactly in float).
TriangleMesh test_sphere() { return vgrade::test::make_sphere(7.3, 9, 13, {1.25, -3.5, 12.0}); }

}  // namespace

TEST_CASE("text formats round trip exactly", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-rt");
  const TriangleMesh sphere = test_sphere();
  const auto expected = vgrade::io::analyze_mesh(sphere);

  struct Case {
    std::string name;
    std::string text;
    std::string format;
  };
  const Case cases[] = {{"s.obj", obj_text(sphere), "obj"},
                        {"s.off", off_text(sphere), "off"},
                        {"s.stl", ascii_stl_text(sphere), "stl-ascii"}};
  for (const Case& c : cases) {
    SECTION(c.name) {
      write_text(dir / c.name, c.text);
      vgrade::io::MeshReadReport report;
      const TriangleMesh back = vgrade::io::read_mesh(dir / c.name, &report);
      CHECK(report.format == c.format);
      CHECK(report.input_triangles == sphere.faces.size());
      CHECK(report.warnings.empty());
      CHECK(back.vertices.size() == sphere.vertices.size());
      require_same_geometry(back, sphere, 0.0);  // doubles written shortest-round-trip
      const auto info = vgrade::io::analyze_mesh(back);
      CHECK(info.watertight);
      CHECK(info.components == 1);
      CHECK(info.volume_mm3 == Approx(expected.volume_mm3).epsilon(1e-12));
    }
  }
}

TEST_CASE("PLY (ASCII and binary) round trips at float precision", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-ply");
  const TriangleMesh sphere = test_sphere();
  for (const bool binary : {false, true}) {
    const fs::path path = dir / (binary ? "b.ply" : "a.ply");
    write_text(path, binary ? ply_binary_text(sphere) : ply_ascii_text(sphere));
    vgrade::io::MeshReadReport report;
    const TriangleMesh back = vgrade::io::read_mesh(path, &report);
    CHECK(report.format == "ply");
    CHECK(back.vertices.size() == sphere.vertices.size());
    require_same_geometry(back, sphere, 2e-6);  // float: 2^-24 relative of ~20 mm
    const auto info = vgrade::io::analyze_mesh(back);
    CHECK(info.watertight);
    CHECK(info.boundary_edges == 0);
  }
}

TEST_CASE("binary STL written and read back, welded in first-seen order", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-stl");
  // Coordinates that floats hold exactly, so the round trip is exact.
  const TriangleMesh box = vgrade::test::make_box({-2.5, 0.0, 1.0}, {7.5, 4.0, 3.25});
  vgrade::io::write_binary_stl(dir / "box.stl", box);
  CHECK(fs::file_size(dir / "box.stl") == 84 + 50 * 12);

  vgrade::io::MeshReadReport report;
  const TriangleMesh back = vgrade::io::read_mesh(dir / "box.stl", &report);
  CHECK(report.format == "stl-binary");
  CHECK(report.input_triangles == 12);
  CHECK(report.merged_vertices == 36 - 8);
  REQUIRE(back.vertices.size() == 8);
  require_same_geometry(back, box, 0.0);
  // First-seen numbering: the first face's corners are vertices 0, 1, 2.
  CHECK(back.faces[0] == std::array<std::uint32_t, 3>{0, 1, 2});
  const auto info = vgrade::io::analyze_mesh(back);
  CHECK(info.volume_mm3 == 10.0 * 4.0 * 2.25);
  CHECK(info.watertight);
}

TEST_CASE("binary STL whose header starts with 'solid' is read as binary", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-solid");
  const TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {1, 2, 3});
  vgrade::io::write_binary_stl(dir / "plain.stl", box);
  std::string bytes = vgrade::read_file(dir / "plain.stl");
  const std::string header = "solid exported by a CAD tool that writes this into binary files";
  std::memcpy(bytes.data(), header.data(), header.size());
  write_text(dir / "solid.stl", bytes);

  vgrade::io::MeshReadReport report;
  const TriangleMesh back = vgrade::io::read_mesh(dir / "solid.stl", &report);
  CHECK(report.format == "stl-binary");
  CHECK(back.faces.size() == 12);
  CHECK(vgrade::io::analyze_mesh(back).volume_mm3 == 6.0);

  // Truncated, the same file must not be mistaken for ASCII.
  write_text(dir / "solid_cut.stl", bytes.substr(0, bytes.size() - 7));
  CHECK_THROWS_WITH(vgrade::io::read_mesh(dir / "solid_cut.stl"),
                    Catch::Matchers::Contains("truncated") && Catch::Matchers::Contains("684"));
}

TEST_CASE("text formats with CRLF line ends; ASCII STL with several solids",
          "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-crlf");
  const TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {1, 2, 3});
  auto crlf = [](const std::string& text) {
    std::string out;
    for (char c : text) {
      if (c == '\n') out += '\r';
      out += c;
    }
    return out;
  };
  write_text(dir / "c.obj", crlf(obj_text(box)));
  write_text(dir / "c.stl", crlf(ascii_stl_text(box)));
  write_text(dir / "c.off", crlf(off_text(box)));
  for (const char* name : {"c.obj", "c.stl", "c.off"}) {
    INFO(name);
    require_same_geometry(vgrade::io::read_mesh(dir / name), box, 0.0);
  }

  const TriangleMesh other = vgrade::test::make_box({5, 0, 0}, {6, 1, 1});
  write_text(dir / "two.stl", ascii_stl_text(box) + ascii_stl_text(other));
  const auto info = vgrade::io::analyze_mesh(vgrade::io::read_mesh(dir / "two.stl"));
  CHECK(info.triangles == 24);
  CHECK(info.components == 2);
  CHECK(info.volume_mm3 == 6.0 + 1.0);
}

TEST_CASE("text formats may start with a UTF-8 byte-order mark", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-bom");
  const TriangleMesh box = vgrade::test::make_box({0, 0, 0}, {1, 2, 3});
  const std::string bom = "\xEF\xBB\xBF";
  write_text(dir / "b.obj", bom + obj_text(box));
  write_text(dir / "b.stl", bom + ascii_stl_text(box));
  write_text(dir / "b.off", bom + off_text(box));
  for (const char* name : {"b.obj", "b.stl", "b.off"}) {
    INFO(name);
    const TriangleMesh back = vgrade::io::read_mesh(dir / name);
    require_same_geometry(back, box, 0.0);
  }
}

TEST_CASE("writer replaces a header that would look like ASCII", "[io][mesh_writer]") {
  const auto dir = vgrade::test::scratch_dir("mesh-hdr");
  vgrade::io::write_binary_stl(dir / "x.stl", vgrade::test::make_box({0, 0, 0}, {1, 1, 1}),
                               "solid trouble");
  const std::string bytes = vgrade::read_file(dir / "x.stl");
  CHECK(bytes.rfind("solid", 0) != 0);
  CHECK(vgrade::io::read_mesh(dir / "x.stl").faces.size() == 12);
}

TEST_CASE("polygons are fan-triangulated; OBJ index forms and negative indices",
          "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-poly");
  // A unit square as a quad (v/vt/vn) and a regular pentagon with negative indices.
  std::string text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2/1/1 3/1/1 4/1/1\n";
  for (int i = 0; i < 5; ++i) {
    const double a = 2.0 * M_PI * i / 5.0;
    text += "v " + num(5.0 + std::cos(a)) + " " + num(std::sin(a)) + " 0\n";
  }
  text += "f -5 -4 -3 -2 -1\n";
  write_text(dir / "poly.obj", text);
  vgrade::io::MeshReadReport report;
  const TriangleMesh mesh = vgrade::io::read_mesh(dir / "poly.obj", &report);
  CHECK(mesh.faces.size() == 2 + 3);
  REQUIRE(report.warnings.size() == 1);
  CHECK(report.warnings[0].find("2 polygons") != std::string::npos);
  const auto info = vgrade::io::analyze_mesh(mesh);
  const double pentagon = 2.5 * std::sin(2.0 * M_PI / 5.0);
  CHECK(info.area_mm2 == Approx(1.0 + pentagon).epsilon(1e-12));
  CHECK(info.components == 2);
  CHECK(info.boundary_edges == 4 + 5);
  CHECK(info.inconsistent_edges == 0);

  // The same pentagon in OFF and in an ASCII STL facet with five vertices.
  std::string off = "OFF 5 1 0\n";
  for (int i = 0; i < 5; ++i) {
    const double a = 2.0 * M_PI * i / 5.0;
    off += num(std::cos(a)) + " " + num(std::sin(a)) + " 0\n";
  }
  off += "5 0 1 2 3 4 255 0 0\n";
  write_text(dir / "penta.off", off);
  const auto off_info = vgrade::io::analyze_mesh(vgrade::io::read_mesh(dir / "penta.off"));
  CHECK(off_info.triangles == 3);
  CHECK(off_info.area_mm2 == Approx(pentagon).epsilon(1e-12));
}

TEST_CASE("welding is exact: -0 meets +0, near-equal stays apart", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-weld");
  write_text(dir / "w.obj",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
             "v -0 -0 -0\nv 1 0 0\nv 0 0 1\n"
             "v 1.0000000000000002 0 0\n"
             "f 1 2 3\nf 4 5 6\nf 1 7 6\n");
  vgrade::io::MeshReadReport report;
  const TriangleMesh mesh = vgrade::io::read_mesh(dir / "w.obj", &report);
  CHECK(report.merged_vertices == 2);
  REQUIRE(mesh.vertices.size() == 5);
  CHECK(mesh.faces[1] == std::array<std::uint32_t, 3>{0, 1, 3});
  CHECK(mesh.faces[2] == std::array<std::uint32_t, 3>{0, 4, 3});
  CHECK(!std::signbit(mesh.vertices[0].x));
}

TEST_CASE("reading is deterministic and independent of earlier reads", "[io][mesh_reader]") {
  const auto path = vgrade::test::model_path("oak_leaf.stl");
  const TriangleMesh a = vgrade::io::read_mesh(path);
  vgrade::io::read_mesh(vgrade::test::model_path("box_20mm_cube.obj"));
  const TriangleMesh b = vgrade::io::read_mesh(path);
  REQUIRE(a.vertices.size() == b.vertices.size());
  CHECK(a.faces == b.faces);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) CHECK(a.vertices[i] == b.vertices[i]);
}

TEST_CASE("every shared model reads with the format and triangle count of SOURCES.md",
          "[io][mesh_reader]") {
  struct Model {
    const char* name;
    const char* format;
    std::size_t triangles;
  };
  const Model models[] = {{"box_20mm_cube.obj", "obj", 12},
                          {"thinwall_two_hollow_squares.obj", "obj", 96},
                          {"box_thinwall_40x40x30_w1.2.stl", "stl-binary", 28},
                          {"benchy_80k.stl", "stl-binary", 80000},
                          {"oak_leaf.stl", "stl-binary", 2896},
                          {"oak_leaf_solid.stl", "stl-binary", 1996},
                          {"maple_leaf.stl", "stl-binary", 96},
                          {"logo_PLA_recycling_symbol.stl", "stl-binary", 1244}};
  for (const Model& m : models) {
    INFO(m.name);
    vgrade::io::MeshReadReport report;
    const TriangleMesh mesh = vgrade::io::read_mesh(vgrade::test::model_path(m.name), &report);
    CHECK(report.format == m.format);
    CHECK(report.input_triangles == m.triangles);
    CHECK(mesh.faces.size() == m.triangles);
    CHECK(report.warnings.empty());
    // Binary STL stores every corner: welding must find the shared vertices.
    if (std::string(m.format) == "stl-binary") CHECK(mesh.vertices.size() < m.triangles);
  }
}

TEST_CASE("every file in tests/bad_inputs is rejected with an InputError naming it",
          "[io][mesh_reader]") {
  const fs::path dir = vgrade::test::source_path("tests/bad_inputs");
  REQUIRE(fs::is_directory(dir));
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const std::string path = entry.path().string();
    INFO(path);
    try {
      vgrade::io::read_mesh(entry.path());
      FAIL("no error for " << path);
    } catch (const InputError& e) {
      CHECK(e.source() == path);
      CHECK(std::string(e.what()).find(entry.path().filename().string()) != std::string::npos);
    }
  }
  CHECK(files >= 20);
}

TEST_CASE("bad inputs say what is wrong", "[io][mesh_reader]") {
  const fs::path dir = vgrade::test::source_path("tests/bad_inputs");
  auto message = [&](const std::string& name) {
    try {
      vgrade::io::read_mesh(dir / name);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  using Catch::Matchers::Contains;
  // 4 triangles need 84 + 4 * 50 = 284 bytes.
  CHECK_THAT(message("truncated.stl"), Contains("284") && Contains("254") && Contains("truncated"));
  CHECK_THAT(message("oversized.stl"), Contains("284") && Contains("301"));
  CHECK_THAT(message("nan.stl"), Contains("triangle 3") && Contains("vertex 2") && Contains("nan"));
  CHECK_THAT(message("inf.stl"), Contains("triangle 4") && Contains("inf"));
  CHECK_THAT(message("empty.stl"), Contains("empty"));
  CHECK_THAT(message("zero_triangles.stl"), Contains("no triangles"));
  CHECK_THAT(message("nan.obj"), Contains("line 2") && Contains("nan"));
  CHECK_THAT(message("unparsable.obj"), Contains("line 2") && Contains("'x'"));
  CHECK_THAT(message("bad_index.obj"), Contains("line 4") && Contains("index 4"));
  CHECK_THAT(message("no_faces.obj"), Contains("no triangles"));
  CHECK_THAT(message("inf.off"), Contains("line 5") && Contains("inf"));
  CHECK_THAT(message("truncated.off"), Contains("truncated"));
  CHECK_THAT(message("ascii_truncated.stl"), Contains("truncated"));
  CHECK_THAT(message("ascii_garbage.stl"), Contains("line 4") && Contains("'zero'"));
  CHECK_THAT(message("truncated.ply"), Contains("truncated"));
  CHECK_THAT(message("garbage.ply"), Contains("not a PLY"));
  CHECK_THAT(message("truncated_binary.ply"), Contains("PLY"));
  CHECK_THAT(message("nan_binary.ply"), Contains("vertex 3") && Contains("nan"));
  CHECK_THAT(message("unknown_extension.xyz"), Contains("unknown mesh format"));
}

TEST_CASE("missing file and folder are InputErrors", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-missing");
  CHECK_THROWS_AS(vgrade::io::read_mesh(dir / "nope.stl"), InputError);
  CHECK_THROWS_WITH(vgrade::io::read_mesh(dir / "nope.obj"), Catch::Matchers::Contains("nope.obj"));
  fs::create_directories(dir / "folder.stl");
  CHECK_THROWS_AS(vgrade::io::read_mesh(dir / "folder.stl"), InputError);
}

TEST_CASE("truncating a valid binary STL anywhere is detected", "[io][mesh_reader]") {
  const auto dir = vgrade::test::scratch_dir("mesh-cut");
  vgrade::io::write_binary_stl(dir / "s.stl", test_sphere());
  const std::string bytes = vgrade::read_file(dir / "s.stl");
  std::mt19937 rng(20261212);
  std::uniform_int_distribution<std::size_t> cut(1, bytes.size() - 1);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t n = cut(rng);
    write_text(dir / "cut.stl", bytes.substr(0, n));
    INFO("cut at " << n << " of " << bytes.size());
    CHECK_THROWS_AS(vgrade::io::read_mesh(dir / "cut.stl"), InputError);
  }
}
