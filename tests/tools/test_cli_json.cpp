// --json on run, validate, info and fields slice: one JSON object on stdout, errors included.
#include <catch2/catch.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::quoted;

namespace {

/// The last line of the output that parses as a JSON object (stderr lines are not JSON).
nlohmann::json json_line(const std::string& output) {
  nlohmann::json found;
  std::size_t start = 0;
  while (start < output.size()) {
    const std::size_t end = output.find('\n', start);
    const std::string line = output.substr(start, end == std::string::npos ? end : end - start);
    if (!line.empty() && line.front() == '{') found = nlohmann::json::parse(line);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return found;
}

}  // namespace

TEST_CASE("json: run, validate, info and fields slice print one JSON object on stdout", "[tools][cli]") {
  const fs::path out = vgrade::test::scratch_dir("cli-json");
  const fs::path job = vgrade::test::source_path("examples/graded-power/job.json");

  const auto v = vgrade::test::run_vgrade("validate " + quoted(job) + " --json");
  REQUIRE(v.exit_code == 0);
  const nlohmann::json vj = json_line(v.output);
  CHECK(vj["ok"] == true);
  CHECK(vj["job"] == "graded-power");
  CHECK(vj["parts"] == 1);

  const auto r = vgrade::test::run_vgrade("run " + quoted(job) + " -o " + quoted(out / "run") +
                                          " --no-previews --json");
  REQUIRE(r.exit_code == 0);
  const nlohmann::json rj = json_line(r.output);
  CHECK(rj["ok"] == true);
  CHECK(rj["layers"] == 40);
  const nlohmann::json report =
      nlohmann::json::parse(vgrade::test::read_bytes(out / "run" / "report.json"));
  CHECK(rj["layers"] == report["layers"]);
  CHECK(rj["segments_graded"] == report["segments_graded"]);
  CHECK(rj["warnings"] == report["warnings"]);
  CHECK(rj["files"].size() == 2);
  CHECK(r.output.find("vgrade run: graded-power") == std::string::npos);  // no human summary

  const auto f = vgrade::test::run_vgrade("fields slice " + quoted(job) + " --plane z=10 -o " +
                                          quoted(out / "s.exr") + " --json");
  REQUIRE(f.exit_code == 0);
  const nlohmann::json fj = json_line(f.output);
  CHECK(fj["width"].get<int>() > 0);
  REQUIRE(fj["channels"].size() == 2);
  CHECK(fj["channels"][0]["name"] == "power_w");
  CHECK(fj["channels"][0]["min"].get<double>() == Approx(800.0).margin(1.0));
  CHECK(fj["channels"][0]["max"].get<double>() == Approx(1400.0).margin(1.0));

  for (const std::string& cmd :
       {"validate " + quoted(out / "missing.json") + " --json",
        "run " + quoted(out / "missing.json") + " -o " + quoted(out / "x") + " --json",
        "info " + quoted(out / "missing.stl") + " --json"}) {
    INFO(cmd);
    const auto e = vgrade::test::run_vgrade(cmd);
    CHECK(e.exit_code == 2);
    const nlohmann::json ej = json_line(e.output);
    CHECK(ej["ok"] == false);
    CHECK(ej["error"]["file"].get<std::string>().find("missing") != std::string::npos);
    CHECK(!ej["error"]["message"].get<std::string>().empty());
  }
}
