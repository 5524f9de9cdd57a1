// Slicing benchmarks: 3DBenchy (80k triangles) at 0.2 mm (240 layers), parallel against a
// sequential baseline in the same run; prints the ratio at the end.
//
// Models are found through $VGRADE_MODELS_DIR, else ../shared/models next to the source tree.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "engine/polygon_ops.hpp"
#include "engine/slicer.hpp"
#include "io/mesh_reader.hpp"

namespace {

std::filesystem::path models_dir() {
  if (const char* env = std::getenv("VGRADE_MODELS_DIR")) return env;
  const auto here = std::filesystem::path(__FILE__).parent_path();
  for (const auto& candidate : {here / ".." / ".." / "shared" / "models",
                                std::filesystem::path("/work/shared/models")})
    if (std::filesystem::exists(candidate / "benchy_80k.stl")) return candidate;
  return here / ".." / ".." / "shared" / "models";
}

const vgrade::TriangleMesh& benchy() {
  static const vgrade::TriangleMesh mesh = vgrade::io::read_mesh(models_dir() / "benchy_80k.stl");
  return mesh;
}

void slice_benchy(benchmark::State& state, vgrade::ExecutionPolicy policy) {
  vgrade::SliceOptions options;
  options.layers.layer_height_mm = 0.2;
  options.policy = policy;
  const vgrade::TriangleMesh& mesh = benchy();
  std::size_t layers = 0;
  for (auto _ : state) {
    const vgrade::LayerStack stack = vgrade::slice_mesh(mesh, options);
    layers = stack.layers.size();
    benchmark::DoNotOptimize(stack.layers.data());
  }
  state.counters["layers"] = static_cast<double>(layers);
  state.counters["triangles"] = static_cast<double>(mesh.faces.size());
}

void BM_SliceBenchySeq(benchmark::State& state) {
  slice_benchy(state, vgrade::ExecutionPolicy::Seq);
}
void BM_SliceBenchyPar(benchmark::State& state) {
  slice_benchy(state, vgrade::ExecutionPolicy::Par);
}
// Process CPU time (all threads) next to wall time: on a shared, loaded machine the CPU column
// is the better estimate of what an idle machine's wall time would be.
BENCHMARK(BM_SliceBenchySeq)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);
BENCHMARK(BM_SliceBenchyPar)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);

/// The loop → ExPolygons step alone, on a fine circle with a hole (a typical hull layer).
void BM_UnionRings(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<vgrade::Polygon> rings(2);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    rings[0].push_back({30.0 * std::cos(a), 30.0 * std::sin(a)});
    rings[1].push_back({10.0 * std::cos(-a), 10.0 * std::sin(-a)});
  }
  for (auto _ : state) benchmark::DoNotOptimize(vgrade::union_rings(rings).size());
  state.SetItemsProcessed(state.iterations() * 2 * n);
}
BENCHMARK(BM_UnionRings)->Arg(256)->Arg(4096);

/// Remembers real times so the sequential / parallel ratio can be printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs)
      if (run.run_type == Run::RT_Iteration) {
        real_ms_[run.run_name.function_name] = run.GetAdjustedRealTime();
        cpu_ms_[run.run_name.function_name] = run.GetAdjustedCPUTime();
      }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const char* seq = "BM_SliceBenchySeq";
    const char* par = "BM_SliceBenchyPar";
    if (!real_ms_.count(seq) || !real_ms_.count(par) || real_ms_[par] <= 0) return;
    std::printf(
        "slice benchy_80k @ 0.2 mm: wall seq %.1f ms, par %.1f ms, seq/par %.2fx; "
        "process CPU seq %.1f ms, par %.1f ms\n",
        real_ms_[seq], real_ms_[par], real_ms_[seq] / real_ms_[par], cpu_ms_[seq], cpu_ms_[par]);
  }

 private:
  std::map<std::string, double> real_ms_;
  std::map<std::string, double> cpu_ms_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
