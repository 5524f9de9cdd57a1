// Batch benchmark: a 50-variant sweep on the emboss-wall example (leaf ESP 1.2..1.8 in 5 steps
// × 10 set-point leads), run with shared work (parallel variants, one JobCache), with sharing
// but one variant after another, and one variant after another without sharing, in the same
// process. Prints the ratios after the table.
//
//   bench_batch [--benchmark_filter=...]
// Previews are off: the figure is about compute (fields dominate), not PNG encoding.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "pipeline/batch.hpp"
#include "io/sweep.hpp"

namespace {

namespace fs = std::filesystem;

fs::path source_dir() { return fs::path(__FILE__).parent_path().parent_path(); }

vgrade::io::Sweep wall_sweep() {
  const std::string base = (source_dir() / "examples/emboss-wall/job.json").string();
  const std::string text = R"({"version": 1, "base_job": ")" + base + R"(", "mode": "product",
    "previews": false,
    "axes": [
      {"path": "channels.esp.fields[0].value", "range": {"from": 1.2, "to": 1.8, "step": 0.15}},
      {"path": "process.lead_mm", "range": {"from": 0.0, "to": 4.5, "step": 0.5}}
    ]})";
  return vgrade::io::parse_sweep(text, "bench_batch sweep", source_dir());
}

std::map<std::string, double> g_seconds;

void run(benchmark::State& state, const char* name, bool shared, bool parallel) {
  const vgrade::io::Sweep sweep = wall_sweep();
  const fs::path out = fs::temp_directory_path() / ("vgrade_bench_batch_" + std::string(name));
  double total = 0;
  int n = 0;
  vgrade::pipeline::BatchResult last;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);  // no resume: every variant computes
    state.ResumeTiming();
    vgrade::pipeline::BatchOptions o;
    o.output_dir = out;
    o.use_cache = shared;
    o.parallel = parallel;
    last = vgrade::pipeline::run_batch(sweep, o);
    total += last.elapsed_s;
    ++n;
  }
  fs::remove_all(out);
  g_seconds[name] = total / n;
  state.counters["variants"] = static_cast<double>(last.records.size());
  state.counters["ok"] = static_cast<double>(last.ok);
  state.counters["field_sets_built"] = static_cast<double>(last.cache.field_set_builds);
  state.counters["s_per_variant"] = total / n / static_cast<double>(last.records.size());
}

void BM_BatchShared(benchmark::State& state) { run(state, "shared", true, true); }
void BM_BatchSharedSerial(benchmark::State& state) { run(state, "shared_serial", true, false); }
void BM_BatchOneByOne(benchmark::State& state) { run(state, "one_by_one", false, false); }

BENCHMARK(BM_BatchShared)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_BatchSharedSerial)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_BatchOneByOne)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  if (g_seconds.count("shared") && g_seconds.count("one_by_one"))
    std::printf("ratio one_by_one / shared = %.2f (%.2f s vs %.2f s for 50 variants)\n",
                g_seconds["one_by_one"] / g_seconds["shared"], g_seconds["one_by_one"],
                g_seconds["shared"]);
  if (g_seconds.count("shared_serial") && g_seconds.count("one_by_one"))
    std::printf("ratio one_by_one / shared_serial = %.2f (sharing alone, no parallel variants)\n",
                g_seconds["one_by_one"] / g_seconds["shared_serial"]);
  benchmark::Shutdown();
  return 0;
}
