// vgrade's modules are loaded only by the processes that need them, watched with glibc's
// LD_DEBUG=files: the OpenVDB module (fields/vdb_module.hpp) and libopenvdb are mapped for a
// ramp (a distance grid) and not for `--version`, a plain slice, a job whose regions are
// evaluated from exact sections or an expression without distances; the 3MF module
// (io/project_3mf_module.hpp) with lib3MF, libzip and libcrypto for a 3MF file and not for
// any of those; the CGAL module (repair/repair_module.hpp) with GMP and MPFR for a repair or a
// self-intersection search (`vgrade info`) and not for a slice or a run; the OpenEXR module
// (io/exr_module.hpp) with OpenEXR for an EXR file (`fields slice`) only; the PLY module
// (io/ply_module.hpp) with OpenMesh for a PLY file only. A module missing from the libraries'
// folder is an internal error naming the paths tried. Volume fields through the CLI:
// tests/tools/test_cli_fields.cpp.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace vgrade;

namespace {

// The build tree: the vgrade binary is in its tools/ folder.
fs::path build_dir() { return fs::path(VGRADE_BINARY).parent_path().parent_path(); }

struct LoaderRun : test::CommandResult {
  std::string loaded;  // LD_DEBUG=files lines naming shared objects loaded
  bool has(const std::string& lib) const { return loaded.find(lib) != std::string::npos; }
  /// True when a library was loaded from `path` under the build tree ("io/libvgrade_exr").
  bool from_build(const std::string& path) const { return has((build_dir() / path).string()); }
};

// Runs vgrade `args` (shell-quoted) with LD_DEBUG=files written to files under `dir`.
LoaderRun run_watched(const std::string& args, const fs::path& dir, const std::string& env = "") {
  const fs::path log = dir / "ld";
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ld.", 0) == 0) fs::remove(e.path());
  LoaderRun r{test::run_shell("LD_DEBUG=files LD_DEBUG_OUTPUT=" + test::quoted(log) + " " + env +
                              " '" + VGRADE_BINARY + "' " + args),
              {}};
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ld.", 0) == 0) {
      const std::string text = test::read_bytes(e.path());
      std::size_t b = 0;
      while (b < text.size()) {
        std::size_t end = text.find('\n', b);
        if (end == std::string::npos) end = text.size();
        const std::string line = text.substr(b, end - b);
        if (line.find("file=") != std::string::npos) r.loaded += line + '\n';
        b = end + 1;
      }
    }
  REQUIRE_FALSE(r.loaded.empty());  // LD_DEBUG worked: libc itself is always listed
  return r;
}

// emboss-wall's job with its meshes named by absolute paths and `channels` replaced.
fs::path wall_job(const fs::path& dir, const nlohmann::json& channels, bool with_leaf) {
  std::ifstream in(test::source_path("examples/emboss-wall/job.json"));
  nlohmann::json job = nlohmann::json::parse(in);
  nlohmann::json parts = nlohmann::json::array();
  for (nlohmann::json part : job["parts"]) {
    if (!with_leaf && part["name"] != "wall") continue;
    part["mesh"] =
        test::source_path("examples/emboss-wall/" + part["mesh"].get<std::string>()).string();
    parts.push_back(part);
  }
  job["parts"] = parts;
  job["channels"] = channels;
  const fs::path file = dir / "job.json";
  std::ofstream(file) << job.dump(2);
  return file;
}

// A tetrahedron as an ASCII PLY file.
fs::path tetrahedron_ply(const fs::path& dir) {
  const fs::path file = dir / "tetra.ply";
  std::ofstream(file) << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 4\n"
                         "property list uchar int vertex_indices\nend_header\n"
                         "0 0 0\n10 0 0\n0 10 0\n0 0 10\n"
                         "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  return file;
}

// The wall with an expression of the position only (no grid).
fs::path expression_job(const fs::path& dir) {
  return wall_job(dir, nlohmann::json::parse(R"({"esp": {"unit": "ratio", "nominal": 1.0,
      "tolerance": 0.01, "fields": [{"type": "expression", "expression": "z < 75 ? 1.2 : 1.0"}]}})"),
                  false);
}

}  // namespace

TEST_CASE("jobs without grids do not load the OpenVDB module", "[tools][cli][fields]") {
  const auto dir = test::scratch_dir("cli-vdb-module-none");
  using test::quoted;

  const LoaderRun version = run_watched("--version", dir);
  CHECK(version.exit_code == 0);
  CHECK_FALSE(version.has("libvgrade_vdb"));
  CHECK_FALSE(version.has("libopenvdb"));
  CHECK(version.has("libvgrade_fields"));  // linked, so the check above can see libraries
  for (const char* lib :
       {"libvgrade_3mf", "lib3MF", "libzip", "libcrypto", "libvgrade_cgal", "libgmp", "libmpfr",
        "libvgrade_exr", "libOpenEXR", "libIex", "libImath", "libvgrade_ply", "libOpenMesh"}) {
    INFO(lib);
    CHECK_FALSE(version.has(lib));
  }
  CHECK(version.has("libvgrade_repair"));

  const auto mesh = test::model_path("box_20mm_cube.obj");
  const LoaderRun slice =
      run_watched("slice " + quoted(mesh) + " --layer-height 0.2 --syntax marlin -o " +
                      quoted(dir / "box.gcode"),
                  dir);
  CHECK(slice.exit_code == 0);
  CHECK(fs::file_size(dir / "box.gcode") > 1000);
  CHECK_FALSE(slice.has("libvgrade_vdb"));
  CHECK_FALSE(slice.has("libopenvdb"));
  CHECK_FALSE(slice.has("libvgrade_3mf"));
  CHECK_FALSE(slice.has("lib3MF"));
  CHECK_FALSE(slice.has("libvgrade_cgal"));
  CHECK_FALSE(slice.has("libgmp"));
  CHECK_FALSE(slice.has("libvgrade_exr"));
  CHECK_FALSE(slice.has("libOpenEXR"));
  CHECK_FALSE(slice.has("libOpenMesh"));

  // The leaf's region without a blend: exact sections, no grid.
  const LoaderRun emboss =
      run_watched("run " + quoted(test::source_path("examples/emboss-wall/job.json")) + " -o " +
                      quoted(dir / "emboss") + " --no-previews -q",
                  dir);
  CHECK(emboss.exit_code == 0);
  const auto emboss_report =
      nlohmann::json::parse(test::read_bytes(dir / "emboss" / "report.json"));
  CHECK(emboss_report["fields"]["grids"].empty());
  CHECK(emboss_report["fields"]["exact_sections"].size() == 1);
  CHECK_FALSE(emboss.has("libvgrade_vdb"));
  CHECK_FALSE(emboss.has("libopenvdb"));
  CHECK_FALSE(emboss.has("libvgrade_cgal"));
  CHECK_FALSE(emboss.has("libOpenEXR"));  // its previews are PNG

  // An expression of the position only.
  const auto expr = expression_job(dir);
  const LoaderRun expression =
      run_watched("run " + quoted(expr) + " -o " + quoted(dir / "expr") + " --no-previews -q", dir);
  CHECK(expression.exit_code == 0);
  const auto expr_report = nlohmann::json::parse(test::read_bytes(dir / "expr" / "report.json"));
  CHECK(expr_report["fields"]["grids"].empty());
  CHECK(expr_report["channels"]["esp"]["max"] == 1.2);
  CHECK_FALSE(expression.has("libvgrade_vdb"));
  CHECK_FALSE(expression.has("libopenvdb"));
}

TEST_CASE("a job with a distance grid loads the OpenVDB module beside libvgrade_fields",
          "[tools][cli][fields]") {
  const auto dir = test::scratch_dir("cli-vdb-module-ramp");
  using test::quoted;
  const LoaderRun ramp =
      run_watched("run " + quoted(test::source_path("examples/graded-power/job.json")) + " -o " +
                      quoted(dir / "out") + " --no-previews -q",
                  dir);
  REQUIRE(ramp.exit_code == 0);
  const nlohmann::json report =
      nlohmann::json::parse(test::read_bytes(dir / "out" / "report.json"));
  CHECK(report["fields"]["grids"].size() == 1);
  CHECK(ramp.has("libvgrade_vdb"));
  CHECK(ramp.has("libopenvdb"));
  // Found beside the library that loads it (the build tree's fields folder).
  CHECK(ramp.from_build("fields/libvgrade_vdb"));
}

TEST_CASE("a missing module is an internal error naming the paths tried",
          "[tools][cli][fields]") {
  // The vgrade libraries copied into a folder without the module, found there first through
  // LD_LIBRARY_PATH (the build tree's RUNPATH comes after it).
  const auto dir = test::scratch_dir("cli-vdb-module-missing");
  const fs::path build = build_dir();
  const fs::path libs = dir / "libs";
  fs::create_directories(libs);
  // Only the libraries' own folders (build/core, build/io, ...): the install tests leave older
  // installed copies under build/tests, and mixing those in crashes the run.
  for (const auto& d : fs::directory_iterator(build)) {
    if (!d.is_directory() || d.path().filename() == "tests") continue;
    for (const auto& e : fs::directory_iterator(d.path())) {
      const std::string name = e.path().filename().string();
      if (name.rfind("libvgrade_", 0) == 0 && name.find(".so.") != std::string::npos &&
          name.find("vgrade_vdb") == std::string::npos && !e.is_symlink())
        fs::copy_file(e.path(), libs / name, fs::copy_options::overwrite_existing);
    }
  }
  // Each library by its SONAME (libvgrade_core.so.0.1): the copies are the full versions.
  for (const auto& e : fs::directory_iterator(libs)) {
    const std::string name = e.path().filename().string();
    const std::string soname = name.substr(0, name.rfind('.'));
    if (soname.find(".so.") != std::string::npos && !fs::exists(libs / soname))
      fs::create_symlink(e.path().filename(), libs / soname);
  }
  // Runs vgrade `args` with the copies only: exit 3, the message naming `module` and the path
  // it was looked for at beside them.
  const auto without_module = [&](const std::string& args, const std::string& module,
                                  const std::string& file) {
    const LoaderRun r = run_watched(args, dir, "LD_LIBRARY_PATH=" + test::quoted(libs));
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains(module) &&
                             Catch::Contains((libs / file).string() + ": not found"));
    return r;
  };
  const LoaderRun run = without_module(
      "run " + test::quoted(test::source_path("examples/graded-power/job.json")) + " -o " +
          test::quoted(dir / "out") + " --no-previews -q",
      "libvgrade_vdb.so", "libvgrade_vdb.so");
  CHECK(run.loaded.find(libs.string() + "/libvgrade_fields") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "out"));

  // The 3MF module likewise. (The copies of libvgrade_io and libvgrade_repair need no library
  // not already loaded, so LD_DEBUG does not name their paths; the messages do: each module was
  // looked for beside its library.)
  without_module("info " + test::quoted(test::source_path("examples/3mf-project/project.3mf")),
                 "3MF module libvgrade_3mf.so", "libvgrade_3mf.so");

  // And the CGAL module: `vgrade repair` writes nothing without it.
  without_module("repair " + test::quoted(test::source_path("examples/emboss-wall/oak_leaf.stl")) +
                     " -o " + test::quoted(dir / "leaf.stl"),
                 "CGAL module libvgrade_cgal.so", "libvgrade_cgal.so");
  CHECK_FALSE(fs::exists(dir / "leaf.stl"));

  // And the OpenEXR module: `fields slice` writes no EXR without it. (It also builds the part's
  // distance grid, so the OpenVDB module joins the copies first.)
  fs::copy_file(build / "fields" / "libvgrade_vdb.so", libs / "libvgrade_vdb.so");
  without_module("fields slice " + test::quoted(expression_job(dir)) +
                     " --plane z=10 --resolution 1 -o " + test::quoted(dir / "slice.exr"),
                 "OpenEXR module libvgrade_exr.so", "libvgrade_exr.so");
  CHECK_FALSE(fs::exists(dir / "slice.exr"));

  // And the PLY module: a PLY file cannot be read without it.
  without_module("info " + test::quoted(tetrahedron_ply(dir)), "PLY module libvgrade_ply.so",
                 "libvgrade_ply.so");
}

TEST_CASE("reading a PLY file loads the PLY module beside libvgrade_io", "[tools][cli][io]") {
  const auto dir = test::scratch_dir("cli-ply-module");
  const LoaderRun info = run_watched("info --json " + test::quoted(tetrahedron_ply(dir)), dir);
  REQUIRE(info.exit_code == 0);
  const std::string json = info.output.substr(info.output.find('{'));
  CHECK(nlohmann::json::parse(json)["triangles"] == 4);
  CHECK(info.has("libOpenMeshCore"));
  CHECK(info.from_build("io/libvgrade_ply"));
}

TEST_CASE("writing an EXR file loads the OpenEXR module beside libvgrade_io", "[tools][cli][io]") {
  const auto dir = test::scratch_dir("cli-exr-module");
  const LoaderRun slice = run_watched("fields slice " + test::quoted(expression_job(dir)) +
                                          " --plane z=10 --resolution 1 -o " +
                                          test::quoted(dir / "slice.exr"),
                                      dir);
  REQUIRE(slice.exit_code == 0);
  CHECK(fs::file_size(dir / "slice.exr") > 500);
  CHECK(slice.has("libOpenEXR"));
  CHECK(slice.from_build("io/libvgrade_exr"));
}

TEST_CASE("a repair and a self-intersection search load the CGAL module beside libvgrade_repair",
          "[tools][cli][repair]") {
  const auto dir = test::scratch_dir("cli-cgal-module");
  const std::string leaf = test::quoted(test::source_path("examples/emboss-wall/oak_leaf.stl"));
  const LoaderRun repair = run_watched("repair " + leaf + " -o " + test::quoted(dir / "leaf.stl"), dir);
  REQUIRE(repair.exit_code == 0);
  CHECK(fs::file_size(dir / "leaf.stl") > 1000);
  CHECK(repair.from_build("repair/libvgrade_cgal"));
  // `vgrade info` counts self-intersecting pairs, through the same module.
  const LoaderRun info = run_watched("info " + leaf, dir);
  REQUIRE(info.exit_code == 0);
  CHECK_THAT(info.output, Catch::Contains("self-intersections: 0 face pairs"));
  CHECK(info.from_build("repair/libvgrade_cgal"));
}

TEST_CASE("reading a 3MF file loads the 3MF module beside libvgrade_io", "[tools][cli][io]") {
  const auto dir = test::scratch_dir("cli-3mf-module");
  const LoaderRun info = run_watched(
      "info " + test::quoted(test::source_path("examples/3mf-project/project.3mf")), dir);
  REQUIRE(info.exit_code == 0);
  CHECK_THAT(info.output, Catch::Contains("triangles"));
  CHECK(info.has("lib3MF"));
  CHECK(info.from_build("io/libvgrade_3mf"));
  // A plain mesh in the same command maps none of it.
  const LoaderRun stl = run_watched(
      "info " + test::quoted(test::source_path("examples/emboss-wall/oak_leaf.stl")), dir);
  REQUIRE(stl.exit_code == 0);
  CHECK_FALSE(stl.has("libvgrade_3mf"));
  CHECK_FALSE(stl.has("lib3MF"));
}
