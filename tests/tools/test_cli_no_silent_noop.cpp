// Ways of getting nothing at all are warnings, with numbers, from validate and run; --strict
// turns them into exit 2 with nothing written; the embed depth the warning suggests works.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "io/mesh_writer.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::quoted;
using vgrade::test::read_bytes;

namespace {

/// An example's job with its meshes made absolute and the child's embed depth set, in `dir`.
fs::path with_embed_depth(const std::string& example, double depth, const fs::path& dir) {
  const fs::path src = vgrade::test::source_path("examples/" + example);
  nlohmann::ordered_json job = nlohmann::ordered_json::parse(read_bytes(src / "job.json"));
  for (auto& p : job["parts"]) {
    p["mesh"] = (src / p["mesh"].get<std::string>()).string();
    if (p.contains("place")) p["place"]["embed_depth_mm"] = depth;
  }
  fs::create_directories(dir);
  const fs::path file = dir / "job.json";
  std::ofstream(file) << job.dump(2);
  return file;
}

/// A shallow "logo" (an 8 × 8 × 1 mm plate) placed on the +X face of the graded-power cube
/// (1 mm beads), raising the laser power inside it; in `dir`.
fs::path logo_on_cube(double depth, const fs::path& dir) {
  fs::create_directories(dir);
  vgrade::io::write_binary_stl(dir / "logo.stl", vgrade::test::make_box({0, 0, 0}, {8, 8, 1}),
                               "logo");
  const fs::path cube = vgrade::test::source_path("examples/graded-power/box_20mm_cube.obj");
  nlohmann::ordered_json job = {
      {"version", 1},
      {"name", "logo-cube"},
      {"parts",
       {{{"name", "cube"}, {"role", "build"}, {"mesh", cube.string()}},
        {{"name", "logo"},
         {"role", "child"},
         {"mesh", "logo.stl"},
         {"place",
          {{"onto", "cube"},
           {"ray", {{"origin", {60, 10, 10}}, {"direction", {-1, 0, 0}}}},
           {"embed_depth_mm", depth}}}}}},
      {"process", {{"layer_height_mm", 0.5}, {"bead_width_mm", 1.0}, {"perimeters", 2},
                   {"infill_density", 0.2}}},
      {"output", {{"dialect", "laser-power"}}},
      {"channels",
       {{"power_w",
         {{"nominal", 1000},
          {"tolerance", 1},
          {"fields", {{{"type", "region"}, {"mesh", "logo"}, {"value", 1200}}}}}}}}};
  const fs::path file = dir / "job.json";
  std::ofstream(file) << job.dump(2);
  return file;
}

/// The embed depth a "would reach it" warning suggests, or a negative number.
double suggested_depth(const std::string& output) {
  std::smatch m;
  static const std::regex re(R"(place\.embed_depth_mm ([0-9.]+) would reach it)");
  return std::regex_search(output, m, re) ? std::stod(m[1]) : -1.0;
}

}  // namespace

TEST_CASE("a child sunk less than half a bead is a warning, and --strict refuses it",
          "[tools][cli][grading]") {
  struct Case {
    std::string example;
    double depth;  ///< less than half the example's bead width
    std::string child;
  };
  for (const Case& c : {Case{"emboss-wall", 1.0, "leaf"}, Case{"logo-cube", 0.3, "logo"}}) {
    INFO(c.example);
    const fs::path root = vgrade::test::scratch_dir("noop-" + c.example);
    const fs::path job = c.example == "logo-cube" ? logo_on_cube(c.depth, root)
                                                  : with_embed_depth(c.example, c.depth, root);

    const auto validate = vgrade::test::run_vgrade("validate " + quoted(job));
    INFO(validate.output);
    CHECK(validate.exit_code == 0);
    CHECK(validate.output.find("child '" + c.child + "' will modulate no deposited path") != std::string::npos);

    const auto run = vgrade::test::run_vgrade("run " + quoted(job) + " -o " + quoted(root / "out") +
                                              " --no-previews -q");
    INFO(run.output);
    REQUIRE(run.exit_code == 0);
    CHECK(run.output.find("child '" + c.child + "' modulates no deposited path") != std::string::npos);
    CHECK(run.output.find("its 1 field(s) change nothing") != std::string::npos);
    const nlohmann::json report = nlohmann::json::parse(read_bytes(root / "out" / "report.json"));
    REQUIRE(report["children"].size() == 1);
    const nlohmann::json& child = report["children"][0];
    CHECK(child["modulated_length_mm"].get<double>() == 0.0);
    CHECK(child["layers_crossed"].get<int>() > 0);
    // It reaches about as deep as it was sunk (in the layer plane: on a curved hull a little
    // more or less).
    CHECK(child["reach_mm"].get<double>() == Approx(c.depth).margin(0.5 * c.depth + 0.05));
    CHECK(child["reach_mm"].get<double>() < child["bead_centre_depth_mm"].get<double>());

    const auto strict = vgrade::test::run_vgrade("run " + quoted(job) + " -o " +
                                                 quoted(root / "strict") + " --no-previews --strict");
    INFO(strict.output);
    CHECK(strict.exit_code == 2);
    CHECK(strict.output.find("refused under --strict") != std::string::npos);
    CHECK(!fs::exists(root / "strict" / "report.json"));

    // The depth the warning suggests modulates the child's face.
    const double suggested = suggested_depth(run.output);
    REQUIRE(suggested > c.depth);
    const fs::path deeper = c.example == "logo-cube"
                                ? logo_on_cube(suggested, root / "deeper")
                                : with_embed_depth(c.example, suggested, root / "deeper");
    const auto fixed = vgrade::test::run_vgrade("run " + quoted(deeper) + " -o " +
                                                quoted(root / "deeper" / "out") + " --no-previews -q");
    INFO(fixed.output);
    REQUIRE(fixed.exit_code == 0);
    CHECK(fixed.output.find("modulates no deposited path") == std::string::npos);
    const nlohmann::json r2 =
        nlohmann::json::parse(read_bytes(root / "deeper" / "out" / "report.json"));
    CHECK(r2["children"][0]["modulated_length_mm"].get<double>() > 0.0);
    CHECK(r2["children"][0]["footprint_covered_fraction"].get<double>() > 0.0);
  }
}

TEST_CASE("batch --strict fails the variants with warnings and exits 2", "[tools][cli][batch]") {
  const fs::path root = vgrade::test::scratch_dir("strict-batch");
  const fs::path job = with_embed_depth("emboss-wall", 1.0, root);
  nlohmann::json sweep = {{"version", 1},
                          {"base_job", job.string()},
                          {"mode", "product"},
                          {"previews", false},
                          {"axes", {{{"path", "parts[1].place.embed_depth_mm"}, {"values", {1.0, 4.5}}}}}};
  std::ofstream(root / "sweep.json") << sweep.dump(2);
  const auto r = vgrade::test::run_vgrade("batch " + quoted(root / "sweep.json") + " -o " +
                                          quoted(root / "out") + " --strict -q");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  const nlohmann::json manifest = nlohmann::json::parse(read_bytes(root / "out" / "manifest.json"));
  CHECK(manifest["summary"]["failed"].get<int>() >= 1);
  bool refused = false;
  for (const auto& v : manifest["variants"])
    if (v.contains("error") &&
        v["error"].get<std::string>().find("refused under --strict") != std::string::npos)
      refused = true;
  CHECK(refused);
}
