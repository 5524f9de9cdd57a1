// `vgrade run` with clipping parts: the graded-power cube with a pocket cut out of its top half,
// and a clipping part that misses the cube (a warning, not an error).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "io/mesh_writer.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::quoted;
using vgrade::test::read_bytes;

namespace {

struct Box {
  std::string name;
  vgrade::Vec3 min, max;
};

/// examples/graded-power/job.json with its mesh path made absolute and `boxes` added as
/// clipping parts (binary STL next to the job), written into `dir`.
fs::path graded_power_with(const fs::path& dir, const std::vector<Box>& boxes) {
  const fs::path example = vgrade::test::source_path("examples/graded-power");
  nlohmann::ordered_json job = nlohmann::ordered_json::parse(read_bytes(example / "job.json"));
  job["parts"][0]["mesh"] = (example / "box_20mm_cube.obj").string();
  for (const Box& b : boxes) {
    vgrade::io::write_binary_stl(dir / (b.name + ".stl"), vgrade::test::make_box(b.min, b.max),
                                 b.name);
    job["parts"].push_back({{"name", b.name}, {"role", "clipping"}, {"mesh", b.name + ".stl"}});
  }
  const fs::path file = dir / "job.json";
  std::ofstream(file) << job.dump(2);
  return file;
}

}  // namespace

TEST_CASE("run: a clipping part cuts a pocket into the cube and report.json says how much",
          "[tools][cli][clipping]") {
  const fs::path root = vgrade::test::scratch_dir("cli-clipping");
  fs::create_directories(root / "plain");
  fs::create_directories(root / "clipped");
  // Pocket 10 × 10 mm from z = 10 mm out through the top (the part reaches 10.3 mm above the
  // cube): the 20 layers of 0.5 mm from z = 10 to 20 lose 100 mm² each.
  const fs::path plain = graded_power_with(root / "plain", {});
  const fs::path clipped = graded_power_with(
      root / "clipped",
      {{"pocket", {5, 5, 10}, {15, 15, 30.3}}, {"stray", {100, 100, 0}, {110, 110, 5}}});
  const auto a = vgrade::test::run_vgrade("run " + quoted(plain) + " -o " +
                                          quoted(root / "out-plain") + " --no-previews");
  const auto b = vgrade::test::run_vgrade("run " + quoted(clipped) + " -o " +
                                          quoted(root / "out-clipped") + " --no-previews");
  INFO(a.output << "\n" << b.output);
  REQUIRE(a.exit_code == 0);
  REQUIRE(b.exit_code == 0);
  CHECK(b.output.find("clipping part 'stray' removes nothing from build part 'cube'") !=
        std::string::npos);
  CHECK(b.output.find("'pocket' removes nothing") == std::string::npos);
  // The surface ramp reads the cube's distance, measured from its mesh, not from the pocket.
  CHECK(b.output.find("fields measure distances from build part 'cube' as meshed") !=
        std::string::npos);
  CHECK(b.output.find("2000.00 mm² removed") != std::string::npos);
  CHECK(a.output.find("fields measure distances") == std::string::npos);

  const std::string gcode_plain = read_bytes(root / "out-plain" / "graded-power.gcode");
  const std::string gcode_clipped = read_bytes(root / "out-clipped" / "graded-power.gcode");
  REQUIRE(!gcode_plain.empty());
  REQUIRE(!gcode_clipped.empty());
  CHECK(gcode_plain != gcode_clipped);

  const auto report_plain = nlohmann::json::parse(read_bytes(root / "out-plain" / "report.json"));
  CHECK_FALSE(report_plain.contains("clipping"));
  const auto report = nlohmann::json::parse(read_bytes(root / "out-clipped" / "report.json"));
  REQUIRE(report.contains("clipping"));
  const auto& c = report["clipping"];
  CHECK(c["area_removed_mm2"].get<double>() == Approx(2000.0).margin(1e-3));
  CHECK(c["volume_removed_mm3"].get<double>() == Approx(1000.0).margin(1e-3));
  CHECK(c["layers_emptied"].get<int>() == 0);
  REQUIRE(c["parts"].size() == 2);
  CHECK(c["parts"][0]["part"] == "pocket");
  CHECK(c["parts"][0]["area_removed_mm2"].get<double>() == Approx(2000.0).margin(1e-3));
  CHECK(c["parts"][0]["layers_touched"].get<int>() == 20);
  CHECK(c["parts"][0]["volume_removed_mm3"].get<double>() == Approx(1000.0).margin(1e-3));
  CHECK(c["parts"][1]["part"] == "stray");
  CHECK(c["parts"][1]["area_removed_mm2"].get<double>() == 0.0);
  CHECK(c["parts"][1]["layers_touched"].get<int>() == 0);
  // Per layer: the layers of the pocket lose 100 mm², the others nothing.
  std::size_t pocket_layers = 0;
  for (const auto& l : report["per_layer"]) {
    const double z = l["z_mm"].get<double>();
    const double expected = z > 10.0 + 1e-9 ? 100.0 : 0.0;
    INFO("z " << z);
    CHECK(l["clipped_area_mm2"].get<double>() == Approx(expected).margin(1e-3));
    if (expected > 0.0) ++pocket_layers;
  }
  CHECK(pocket_layers == 20);
  // The warning is in report.json too.
  bool warned = false;
  for (const auto& w : report["warnings"])
    warned = warned || w.get<std::string>().find("'stray' removes nothing") != std::string::npos;
  CHECK(warned);
  // Less material is printed.
  CHECK(report["deposition_length_mm"].get<double>() <
        report_plain["deposition_length_mm"].get<double>());
  // The same bytes on one thread.
  const auto serial = vgrade::test::run_vgrade("run " + quoted(clipped) + " -o " +
                                               quoted(root / "out-serial") +
                                               " --no-previews --threads 1 -q");
  REQUIRE(serial.exit_code == 0);
  CHECK(read_bytes(root / "out-serial" / "graded-power.gcode") == gcode_clipped);
  CHECK(read_bytes(root / "out-serial" / "report.json") ==
        read_bytes(root / "out-clipped" / "report.json"));
  fs::remove_all(root);
}

TEST_CASE("validate: a clipping part whose box misses the build part is a warning with numbers",
          "[tools][cli][clipping]") {
  const fs::path root = vgrade::test::scratch_dir("cli-clipping-validate");
  const fs::path job = graded_power_with(root, {{"stray", {100, 100, 0}, {110, 110, 5}},
                                                {"pocket", {5, 5, 10}, {15, 15, 30.3}}});
  const auto r = vgrade::test::run_vgrade("validate " + quoted(job));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("clipping part 'stray' removes nothing from build part 'cube': their "
                      "bounding boxes do not overlap (100.00–110.00 × 100.00–110.00 × "
                      "0.00–5.00 mm and 0.00–20.00 × 0.00–20.00 × 0.00–20.00 mm)") !=
        std::string::npos);
  CHECK(r.output.find("'pocket' removes nothing") == std::string::npos);
  fs::remove_all(root);
}

TEST_CASE("run: clipping parts that remove the whole build part are an input error",
          "[tools][cli][clipping]") {
  const fs::path root = vgrade::test::scratch_dir("cli-clipping-all");
  const fs::path job = graded_power_with(root, {{"everything", {-1, -1, -1}, {21, 21, 21}}});
  const auto r = vgrade::test::run_vgrade("run " + quoted(job) + " -o " + quoted(root / "out") +
                                          " --no-previews");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("remove all of build part 'cube'") != std::string::npos);
  CHECK_FALSE(fs::exists(root / "out" / "report.json"));
  fs::remove_all(root);
}
