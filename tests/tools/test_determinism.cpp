// `vgrade run` gives byte-identical output (G-code, report.json and previews) at any thread
// count and from one run to the next: examples/graded-power and examples/emboss-wall at
// --threads 1, 2 and 8, and 8 twice in a row.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

using vgrade::test::quoted;

using vgrade::test::read_bytes;

std::map<std::string, std::string> tree(const fs::path& dir) {
  return vgrade::test::files_below(dir);
}

/// Index of the first differing byte, or -1.
long first_difference(const std::string& a, const std::string& b) {
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] != b[i]) return static_cast<long>(i);
  return a.size() == b.size() ? -1 : static_cast<long>(n);
}

void check_deterministic(const std::string& example, const std::string& gcode_name) {
  const fs::path job = vgrade::test::source_path("examples/" + example + "/job.json");
  const fs::path scratch = vgrade::test::scratch_dir("determinism-" + example);
  std::map<std::string, std::string> reference;
  int run = 0;
  for (const int threads : {1, 2, 8, 8}) {
    const fs::path out = scratch / ("run" + std::to_string(run++) + "_t" + std::to_string(threads));
    const auto result = vgrade::test::run_vgrade("run " + quoted(job) + " -o " + quoted(out) +
                                                 " --threads " + std::to_string(threads) + " -q");
    INFO(example << " --threads " << threads << "\n" << result.output);
    REQUIRE(result.exit_code == 0);
    const auto files = tree(out);
    REQUIRE(files.count(gcode_name) == 1);
    REQUIRE(files.count("report.json") == 1);
    CHECK(files.at(gcode_name).size() > 1000);
    if (reference.empty()) {
      reference = files;
      continue;
    }
    REQUIRE(files.size() == reference.size());
    for (const auto& [name, bytes] : reference) {
      INFO(name);
      REQUIRE(files.count(name) == 1);
      CHECK(first_difference(files.at(name), bytes) == -1);
    }
  }
  fs::remove_all(scratch);
}

}  // namespace

TEST_CASE("graded-power is byte-identical at 1, 2 and 8 threads and run to run",
          "[tools][determinism][slow]") {
  check_deterministic("graded-power", "graded-power.gcode");
}

TEST_CASE("emboss-wall is byte-identical at 1, 2 and 8 threads and run to run",
          "[tools][determinism][slow]") {
  check_deterministic("emboss-wall", "emboss-wall.gcode");
}
