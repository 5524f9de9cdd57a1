// A job whose grade would explode (a tolerance of 1e-9 with set-point ramps of a million steps
// per change) is refused quickly, naming the key to change, with nothing written.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::quoted;
using vgrade::test::read_bytes;

TEST_CASE("run: a grade past the piece budget is refused naming the tolerance",
          "[tools][cli][grading]") {
  const fs::path root = vgrade::test::scratch_dir("grade-budget");
  const fs::path example = vgrade::test::source_path("examples/graded-power");
  nlohmann::json job = nlohmann::json::parse(read_bytes(example / "job.json"));
  job["parts"][0]["mesh"] = (example / "box_20mm_cube.obj").string();
  job["process"]["min_segment_mm"] = 1e-9;
  job["process"]["setpoint_ramp_mm"] = 1000;
  job["channels"]["power_w"]["tolerance"] = 1e-9;
  job["output"]["power_decimals"] = 9;
  std::ofstream(root / "job.json") << job.dump(2);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = vgrade::test::run_vgrade("run " + quoted(root / "job.json") + " -o " +
                                          quoted(root / "out") + " --no-previews");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(r.output << "\n(" << s << " s)");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("channels.power_w.tolerance") != std::string::npos);
  CHECK(r.output.find("constant pieces") != std::string::npos);
  CHECK(!fs::exists(root / "out" / "graded-power.gcode"));
}
