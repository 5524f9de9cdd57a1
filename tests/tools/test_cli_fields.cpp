// Every field type through the CLI, on files the CLI itself wrote: `vgrade fields slice --vdb`
// writes a job's distance grids, and a `volume` field of another job reads them back in
// `vgrade validate` and `vgrade run` (this once failed with "Grid type Tree_float_5_4_3 is not
// registered": the run never initialised OpenVDB, and the unit test initialised it itself).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/atomic_file.hpp"
#include "io/gcode_reader.hpp"
#include "test_support.hpp"

using namespace vgrade;
namespace fs = std::filesystem;

TEST_CASE("a volume field reads the grids vgrade fields slice --vdb wrote", "[tools][cli][fields]") {
  const fs::path dir = test::scratch_dir("cli-volume-field");
  const fs::path cube_job = test::source_path("examples/graded-power/job.json");
  const auto sliced = test::run_vgrade("fields slice " + test::quoted(cube_job) +
                                       " --plane z=10 --resolution 1 -o " +
                                       test::quoted(dir / "slice.exr") + " --vdb " +
                                       test::quoted(dir / "grids.vdb"));
  INFO(sliced.output);
  REQUIRE(sliced.exit_code == 0);
  REQUIRE(fs::exists(dir / "grids.vdb"));

  nlohmann::json job = nlohmann::json::parse(vgrade::read_file(cube_job));
  job["name"] = "volume-field";
  job["parts"][0]["mesh"] = test::source_path("examples/graded-power/box_20mm_cube.obj").string();
  job["channels"]["power_w"]["nominal"] = 0;
  // The channel carries a signed distance, not a power: its values are negative inside, below
  // power_w's default min of 0.
  job["channels"]["power_w"]["min"] = -100;
  job["channels"]["power_w"]["tolerance"] = 0.05;
  job["channels"]["power_w"]["fields"] = nlohmann::json::array(
      {{{"type", "volume"}, {"file", (dir / "grids.vdb").string()}, {"grid", "sdf.cube"}}});
  job["output"]["power_decimals"] = 2;
  std::ofstream(dir / "job.json") << job.dump(2);

  const auto valid = test::run_vgrade("validate " + test::quoted(dir / "job.json"));
  INFO(valid.output);
  REQUIRE(valid.exit_code == 0);
  const auto run = test::run_vgrade("run " + test::quoted(dir / "job.json") + " -o " +
                                    test::quoted(dir / "out") + " --no-previews -q");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  // The grid is the cube's signed distance (its band widened for the job's 4 mm ramp): the
  // written value is the (negative) depth of the bead centre, the outer bead 0.5 mm in.
  const io::GcodeProgram program = io::read_gcode_file(dir / "out" / "volume-field.gcode");
  const int word = program.word_index("S");
  REQUIRE(word >= 0);
  std::size_t graded = 0, outer = 0;
  for (const io::GcodeLayer& layer : program.layers)
    for (const io::GcodeMove& m : layer.moves) {
      if (!m.deposition) continue;
      const double s = m.values[static_cast<std::size_t>(word)];
      CHECK(s <= 0.0);
      CHECK(s >= -10.01);  // the cube is 20 mm wide
      graded += s < -0.01;
      outer += std::fabs(s + 0.5) < 0.05;
    }
  CHECK(outer > 20);
  CHECK(graded > 100);
  fs::remove_all(dir);
}

TEST_CASE("fields slice refuses a resolution it cannot honour, before building anything",
          "[tools][cli][fields]") {
  const fs::path dir = test::scratch_dir("cli-fields-resolution");
  const std::string job = test::quoted(test::source_path("examples/graded-power/job.json"));
  // 1e-9 mm once skipped the pixel limit through an undefined float-to-int cast and wrote a
  // 1 x 1 EXR; nan and negative values were ignored (the voxel size was used instead).
  for (const std::string& bad : {"1e-9", "nan", "-1", "inf"}) {
    INFO(bad);
    const auto r = test::run_vgrade("fields slice " + job + " --plane z=10 --resolution " + bad +
                                    " -o " + test::quoted(dir / "s.exr"));
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("--resolution") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "s.exr"));
  }
  const auto tiny = test::run_vgrade("fields slice " + job + " --plane z=10 --resolution 1e-9 -o " +
                                     test::quoted(dir / "s.exr"));
  CHECK(tiny.output.find("too many") != std::string::npos);
  fs::remove_all(dir);
}
