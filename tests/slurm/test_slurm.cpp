// `vgrade batch` under a real Slurm scheduler (label slurm): a single-node cluster brought up
// by scripts/slurm-local.sh runs the README's job-array script (extracted from the README, not
// a copy) and a dependent merge job. Needs root and Debian's slurm-wlm and munge, which
// scripts/setup.sh installs; without them the test fails, it is not skipped.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include "test_support.hpp"

using namespace vgrade;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Removes a folder at the end of a scope (declared before the Cluster that lives in it, so the
/// daemons are stopped first).
struct RemovedAtEnd {
  fs::path dir;
  ~RemovedAtEnd() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

/// The cluster for one test: started in its own folder, stopped (its daemons only) at the end.
struct Cluster {
  fs::path dir;
  std::string env;  ///< "SLURM_CONF=... " prefix for commands

  explicit Cluster(const fs::path& d) : dir(d) {
    const auto r = test::run_shell("bash " + test::quoted(test::source_path("scripts/slurm-local.sh")) +
                         " start " + test::quoted(dir));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    env = "SLURM_CONF=" + test::quoted(dir / "slurm.conf") + " ";
  }
  ~Cluster() {
    test::run_shell("bash " + test::quoted(test::source_path("scripts/slurm-local.sh")) + " stop " +
          test::quoted(dir));
  }
  /// sbatch --parsable: the job id.
  std::string submit(const std::string& args) {
    const auto r = test::run_shell(env + "sbatch --parsable " + args);
    INFO("sbatch " << args << "\n" << r.output);
    REQUIRE(r.exit_code == 0);
    std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
    REQUIRE_FALSE(id.empty());
    return id;
  }
  /// squeue's states of job `id` (with its array tasks): "" when it has left the queue.
  std::string states(const std::string& id) {
    return test::run_shell(env + "squeue -h -j " + id + " -o '%i %T'").output;
  }
  void wait_gone(const std::string& id, double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::string s;
    while (std::chrono::steady_clock::now() < until) {
      s = states(id);
      if (s.find_first_not_of(" \n") == std::string::npos || s.find("Invalid job id") != std::string::npos)
        return;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    FAIL("job " << id << " still queued after " << timeout_s << " s:\n" << s);
  }
};

/// The README's Slurm array script: the ```bash block holding `#SBATCH --array`.
std::string readme_array_script() {
  const std::string text = test::read_bytes(test::source_path("README.md"));
  const std::regex block("```bash\\n([\\s\\S]*?)```");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), block);
       it != std::sregex_iterator(); ++it) {
    std::string s = (*it)[1].str();
    if (s.find("#SBATCH --array") == std::string::npos) continue;
    // The block is indented inside a list item.
    s = std::regex_replace(s, std::regex("(^|\\n)  "), "$1");
    return s;
  }
  FAIL("README.md has no ```bash block with #SBATCH --array");
  return {};
}

/// The sweep: the shipped example's 5 × 4 = 20 variants, with one ESP axis point made invalid
/// (ESP must be > 0), so the 4 variants with it fail.
fs::path write_sweep(const fs::path& dir) {
  json sweep = json::parse(test::read_bytes(test::source_path("examples/sweep-esp/sweep.json")));
  sweep["base_job"] = test::source_path("examples/emboss-wall/job.json").string();
  sweep["previews"] = false;
  sweep["axes"][0] = {{"path", "channels.esp.fields[0].value"},
                      {"values", {1.2, 1.35, -1.0, 1.65, 1.8}}};
  const fs::path p = dir / "sweep.json";
  std::ofstream(p) << sweep.dump(2);
  return p;
}

/// The same 20 variants as write_sweep's, as a "list" sweep in product order, with task 1's
/// second and third variants (indices 3 and 5 of a 2-task array) made slow (about 4 s each in
/// release: the leaf's field blended over 1 mm, so it needs a 0.12 mm grid): the cancel test's
/// window. Without them a task's 10 variants took about a second, and in CI task 1 finished all
/// of them before scancel reached it.
fs::path write_slow_list_sweep(const fs::path& dir) {
  json sweep = json::parse(test::read_bytes(write_sweep(dir)));
  json variants = json::array();
  for (const json& esp : sweep["axes"][0]["values"])
    for (const double lead : {0.0, 0.5, 1.0, 2.0}) {
      json v = {{"channels.esp.fields[0].value", esp}, {"process.lead_mm", lead}};
      if (variants.size() == 3 || variants.size() == 5) {
        v["channels.esp.fields[0].blend_mm"] = 1.0;
        v["fields.voxel_mm"] = 0.12;
      }
      variants.push_back(v);
    }
  sweep.erase("axes");
  sweep["mode"] = "list";
  sweep["variants"] = variants;
  const fs::path p = dir / "sweep-list.json";
  std::ofstream(p) << sweep.dump(2);
  return p;
}

using Files = std::map<std::string, std::string>;

/// Every variant folder's files, by variant id.
std::map<std::string, Files> variant_files(const fs::path& out) {
  std::map<std::string, Files> v;
  for (const auto& e : fs::directory_iterator(out))
    if (e.is_directory() && fs::exists(e.path() / "report.json"))
      v[e.path().filename().string()] = test::files_below(e.path());
  return v;
}

std::string bin_dir() { return fs::path(VGRADE_BINARY).parent_path().string(); }

}  // namespace

TEST_CASE("the README's array script and a merge job finish a sweep under Slurm",
          "[slurm][batch]") {
  const RemovedAtEnd scratch{test::scratch_dir("slurm-sweep")};
  const fs::path& dir = scratch.dir;
  Cluster cluster(dir / "cluster");
  const fs::path sweep = write_sweep(dir);
  const fs::path script = dir / "array.sh";
  std::ofstream(script) << readme_array_script();
  fs::create_directories(dir / "logs");

  // The reference: the same sweep run by a local `vgrade batch`.
  const auto local = test::run_vgrade("batch " + test::quoted(sweep) + " -o " +
                                      test::quoted(dir / "local") + " --threads 2");
  INFO(local.output);
  REQUIRE(local.exit_code == 1);  // the 4 invalid variants
  const auto want = variant_files(dir / "local");
  REQUIRE(want.size() == 16);

  // 4 tasks of 1 CPU on this 2-CPU node; the script's own #SBATCH lines give the rest.
  const fs::path out = dir / "cluster-out";
  const std::string exports = "--export=ALL,PATH=" + bin_dir() + ":/usr/bin:/bin,SWEEP=" +
                              sweep.string() + ",OUT=" + out.string() + ",GRIDS=" +
                              (dir / "grids").string();
  const std::string common = "--chdir=" + test::quoted(dir) + " " + exports + " ";
  const std::string array =
      cluster.submit(common + "--array=0-3 --cpus-per-task=1 --mem=1G " + test::quoted(script));
  const std::string merge = cluster.submit(
      common + "--dependency=afterany:" + array + " --mem=1G -o " +
      test::quoted(dir / "logs" / "merge.out") + " --wrap 'vgrade batch --merge \"$OUT\"'");
  cluster.wait_gone(merge, 600);

  const std::string merge_log = test::read_bytes(dir / "logs" / "merge.out");
  INFO("merge log:\n" << merge_log);
  const json manifest = json::parse(test::read_bytes(out / "manifest.json"));
  REQUIRE(manifest["variants"].size() == 20);
  std::set<std::size_t> seen;
  std::size_t failed = 0;
  for (const json& v : manifest["variants"]) {
    seen.insert(v["index"].get<std::size_t>());
    if (v["status"] == "failed") {
      ++failed;
      CHECK(v["error"].get<std::string>().find("channels.esp") != std::string::npos);
    } else {
      CHECK(v["status"] == "ok");
    }
  }
  CHECK(seen.size() == 20);  // every variant once
  CHECK(failed == 4);
  CHECK(variant_files(out) == want);  // byte-identical to the local batch
}

TEST_CASE("a task cancelled mid-run is completed by resubmitting the array, without redoing "
          "finished variants",
          "[slurm][batch]") {
  const RemovedAtEnd scratch{test::scratch_dir("slurm-cancel")};
  const fs::path& dir = scratch.dir;
  Cluster cluster(dir / "cluster");
  const fs::path sweep = write_slow_list_sweep(dir);
  const fs::path script = dir / "array.sh";
  std::ofstream(script) << readme_array_script();
  fs::create_directories(dir / "logs");
  const fs::path out = dir / "out";
  const std::string common = "--chdir=" + test::quoted(dir) + " --export=ALL,PATH=" + bin_dir() +
                             ":/usr/bin:/bin,SWEEP=" + sweep.string() + ",OUT=" + out.string() +
                             ",GRIDS=" + (dir / "grids").string() + " ";
  // Two tasks of 10 variants each, so a task is cancelled between two of its variants.
  const std::string array =
      cluster.submit(common + "--array=0-1 --cpus-per-task=1 --mem=1G " + test::quoted(script));
  // Cancel task 1 while it runs, once two variants are finished: its slow variants 3 and 5
  // leave several seconds in which it has finished at most one.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  bool cancelled = false;
  while (!cancelled && std::chrono::steady_clock::now() < until) {
    std::size_t done = 0;
    if (fs::exists(out))
      for (const auto& e : fs::directory_iterator(out))
        if (e.is_directory() && fs::exists(e.path() / ".input-hash") &&
            e.path().filename().string().find(".tmp-") == std::string::npos)
          ++done;
    if (done >= 2 && cluster.states(array).find(array + "_1 RUNNING") != std::string::npos) {
      REQUIRE(test::run_shell(cluster.env + "scancel " + array + "_1").exit_code == 0);
      cancelled = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  REQUIRE(cancelled);
  cluster.wait_gone(array, 600);
  // What is finished now, with each report's inode and time: none of it may be redone.
  std::map<std::string, std::pair<ino_t, long>> finished;
  for (const auto& [id, files] : variant_files(out)) {
    struct stat st {};
    REQUIRE(::stat((out / id / "report.json").c_str(), &st) == 0);
    finished[id] = {st.st_ino, st.st_mtim.tv_nsec + st.st_mtim.tv_sec * 1000000000L};
  }
  const std::size_t before = finished.size();
  INFO(before << " variants were finished when the array ended");
  CHECK(before < 16);  // the cancelled task left work undone

  const std::string again =
      cluster.submit(common + "--array=0-1 --cpus-per-task=1 --mem=1G " + test::quoted(script));
  const std::string merge = cluster.submit(
      common + "--dependency=afterany:" + again + " --mem=1G -o " +
      test::quoted(dir / "logs" / "merge.out") + " --wrap 'vgrade batch --merge \"$OUT\"'");
  cluster.wait_gone(merge, 600);
  INFO("merge log:\n" << test::read_bytes(dir / "logs" / "merge.out"));
  const json manifest = json::parse(test::read_bytes(out / "manifest.json"));
  CHECK((!manifest.contains("missing") || manifest["missing"].empty()));
  REQUIRE(manifest["variants"].size() == 20);
  std::size_t skipped = 0;
  for (const json& v : manifest["variants"]) {
    const std::string id = v["id"].get<std::string>();
    if (finished.count(id)) {
      CHECK(v["status"] == "skipped");
      ++skipped;
      struct stat st {};
      REQUIRE(::stat((out / id / "report.json").c_str(), &st) == 0);
      CHECK(st.st_ino == finished[id].first);
    } else {
      CHECK((v["status"] == "ok" || v["status"] == "failed"));
    }
  }
  CHECK(skipped == before);
  CHECK(variant_files(out).size() == 16);
}
