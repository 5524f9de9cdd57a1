// Clipping benchmark: three boxes cut out of 3DBenchy (80k triangles) at 0.2 mm (240 layers):
// slicing the boxes at the build's planes and clip_layers, sequential and parallel, against
// slicing Benchy itself in the same run; prints the ratio clipping / slicing at the end.
//
// Models are found through $VGRADE_MODELS_DIR, else ../shared/models next to the source tree.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/clipping.hpp"
#include "engine/slicer.hpp"
#include "io/mesh_reader.hpp"

namespace {

std::filesystem::path models_dir() {
  if (const char* env = std::getenv("VGRADE_MODELS_DIR")) return env;
  const auto here = std::filesystem::path(__FILE__).parent_path();
  for (const auto& candidate :
       {here / ".." / ".." / "shared" / "models", std::filesystem::path("/work/shared/models")})
    if (std::filesystem::exists(candidate / "benchy_80k.stl")) return candidate;
  return here / ".." / ".." / "shared" / "models";
}

const vgrade::TriangleMesh& benchy() {
  static const vgrade::TriangleMesh mesh = vgrade::io::read_mesh(models_dir() / "benchy_80k.stl");
  return mesh;
}

vgrade::TriangleMesh box(vgrade::Vec3 lo, vgrade::Vec3 hi) {
  vgrade::TriangleMesh m;
  m.vertices = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  m.faces = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
             {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  return m;
}

/// Benchy's bounds are (0, 0, 0)..(60, 31, 48) mm: a cut through the cabin, the top 8 mm and a
/// box beside the hull.
const std::vector<vgrade::TriangleMesh>& boxes() {
  static const std::vector<vgrade::TriangleMesh> b{box({21, -5, 14.437}, {39, 17, 28.837}),
                                                   box({-5, -5, 40.05}, {70, 40, 60}),
                                                   box({100, 100, 0}, {110, 110, 5})};
  return b;
}

vgrade::SliceOptions options(vgrade::ExecutionPolicy policy) {
  vgrade::SliceOptions o;
  o.layers.layer_height_mm = 0.2;
  o.policy = policy;
  return o;
}

void BM_SliceBenchy(benchmark::State& state) {
  const vgrade::SliceOptions o = options(vgrade::ExecutionPolicy::Par);
  for (auto _ : state) benchmark::DoNotOptimize(vgrade::slice_mesh(benchy(), o).layers.data());
}

void clip_benchy(benchmark::State& state, vgrade::ExecutionPolicy policy) {
  const vgrade::SliceOptions o = options(policy);
  const vgrade::LayerStack build = vgrade::slice_mesh(benchy(), o);
  vgrade::ClippingOptions co;
  co.policy = policy;
  double removed = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    vgrade::LayerStack stack = build;
    state.ResumeTiming();
    std::vector<vgrade::ClippingPart> parts;
    for (std::size_t k = 0; k < boxes().size(); ++k)
      parts.push_back(vgrade::slice_clipping_part("box" + std::to_string(k), boxes()[k], stack, o));
    removed = vgrade::clip_layers(stack, parts, co).area_removed_mm2;
    benchmark::DoNotOptimize(stack.layers.data());
  }
  state.counters["area_removed_mm2"] = removed;
}

void BM_ClipBenchySeq(benchmark::State& state) { clip_benchy(state, vgrade::ExecutionPolicy::Seq); }
void BM_ClipBenchyPar(benchmark::State& state) { clip_benchy(state, vgrade::ExecutionPolicy::Par); }

BENCHMARK(BM_SliceBenchy)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_ClipBenchySeq)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_ClipBenchyPar)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

/// Remembers real times so the clipping / slicing ratio can be printed at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs)
      if (run.run_type == Run::RT_Iteration)
        real_ms_[run.run_name.function_name] = run.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const char* slice = "BM_SliceBenchy";
    const char* par = "BM_ClipBenchyPar";
    if (!real_ms_.count(slice) || !real_ms_.count(par) || real_ms_[slice] <= 0) return;
    std::printf(
        "clip 3 boxes from benchy_80k @ 0.2 mm: %.1f ms parallel, %.2fx slicing Benchy "
        "(%.1f ms)\n",
        real_ms_[par], real_ms_[par] / real_ms_[slice], real_ms_[slice]);
  }

 private:
  std::map<std::string, double> real_ms_;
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
