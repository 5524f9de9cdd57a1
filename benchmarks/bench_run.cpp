// End-to-end job benchmarks (load → place → slice → plan → fields → grade → G-code text):
// the grading overhead of a child against the same job without it, measured in one run.
//
//   bench_run [--benchmark_filter=...]
// Prints the ratios child/plain after the Google Benchmark table.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "io/gcode_writer.hpp"
#include "io/job_file.hpp"
#include "pipeline/job_runner.hpp"

namespace {

std::filesystem::path source_dir() {
  std::filesystem::path here = std::filesystem::path(__FILE__).parent_path().parent_path();
  return here;
}

vgrade::io::Job load(const std::string& example) {
  return vgrade::io::load_job(source_dir() / "examples" / example / "job.json");
}

/// The same job with only its build part.
vgrade::io::Job build_part_only(vgrade::io::Job job) {
  std::erase_if(job.parts, [](const vgrade::io::Part& p) { return p.role != vgrade::io::PartRole::Build; });
  return job;
}

/// The same job with its child parts removed and no fields: the plain slicing baseline.
vgrade::io::Job without_grading(vgrade::io::Job job) {
  job = build_part_only(std::move(job));
  for (auto& c : job.channels) c.fields.clear();
  return job;
}

/// Benchy with the leaf plus a power ramp from the hull surface (two graded channels).
vgrade::io::Job benchy_leaf_and_ramp() {
  vgrade::io::Job job = load("emboss-benchy");
  vgrade::fields::ChannelSpec power;
  power.name = "power_w";
  power.unit = std::string{"W"};  // a literal assign trips GCC 12's false -Wrestrict
  power.nominal = 1000;
  power.tolerance = 10;
  vgrade::fields::RampField ramp;
  ramp.d_from_mm = -2.0;
  ramp.d_to_mm = 0.0;
  ramp.value_from = 1200;
  ramp.value_to = 900;
  ramp.continuity = vgrade::fields::Continuity::Smoothstep;
  power.fields.push_back({"hull ramp", ramp});
  job.channels.push_back(power);
  return job;
}

/// The same with the hull's grid at 0.8 mm and exact distances (the default): each sample takes
/// the distance to the mesh triangles nearest it. Against exact distances on a 0.1 mm grid the
/// power differs by more than twice the 10 W tolerance on 0.07 % of the path (worst 53 W).
vgrade::io::Job benchy_leaf_and_coarse_ramp() {
  vgrade::io::Job job = benchy_leaf_and_ramp();
  job.sdf.mesh_voxel_mm[job.build_part().name] = 0.8;
  return job;
}

/// Issue 18's target 3: Benchy with only the hull ramp (no child), its grid at 0.8 mm with
/// exact distances, and min_segment_mm 0.05, where the written power holds the 10 W tolerance
/// on 99.99 % of the path (report.json's accounting; at 0.2 mm the merges put 1.9 % outside).
/// Its baseline is benchy_plain_fine, the same job without the ramp.
vgrade::io::Job benchy_hull_ramp() {
  vgrade::io::Job job = build_part_only(benchy_leaf_and_coarse_ramp());
  job.channels.erase(job.channels.begin());  // the leaf's esp channel
  job.output.gcode.dialect = vgrade::io::GcodeDialect::LaserPower;
  job.process.min_segment_mm = 0.05;
  return job;
}

/// The trilinear baseline of the same accuracy: a 0.1 mm grid read between voxel centres
/// (0.004 % of the path over 20 W off; at 0.4 mm trilinear it is 3.5 %, worst 49 W).
vgrade::io::Job benchy_leaf_and_trilinear_ramp() {
  vgrade::io::Job job = benchy_leaf_and_ramp();
  job.sdf.exact_distances = false;
  return job;
}

/// Benchy with the leaf plus a power halo ramped with distance from the leaf (1200 W on its
/// surface to nominal 1000 W 2 mm away; no contribution further out, none inside the leaf's
/// exact section), the leaf's grid at 0.4 mm with exact distances.
vgrade::io::Job benchy_leaf_and_halo() {
  vgrade::io::Job job = load("emboss-benchy");
  vgrade::fields::ChannelSpec power;
  power.name = "power_w";
  power.unit = std::string{"W"};
  power.nominal = 1000;
  power.tolerance = 10;
  vgrade::fields::RampField ramp;
  ramp.mesh = "leaf";
  ramp.d_from_mm = 0.0;
  ramp.d_to_mm = 2.0;
  ramp.value_from = 1200;
  ramp.value_to = 1000;
  ramp.clamp = false;
  power.fields.push_back({"leaf halo", ramp});
  job.channels.push_back(power);
  job.sdf.mesh_voxel_mm["leaf"] = 0.4;
  return job;
}

std::map<std::string, double> g_seconds;

void run_job(benchmark::State& state, const vgrade::io::Job& job, const std::string& key) {
  double total = 0.0;
  std::size_t n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    vgrade::pipeline::JobResult r = vgrade::pipeline::compute_job(job);
    std::string gcode = vgrade::io::gcode_to_string(r.graded, job.output.gcode);
    benchmark::DoNotOptimize(gcode.data());
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++n;
    state.counters["segments"] = static_cast<double>(r.graded.segment_count());
  }
  g_seconds[key] = total / static_cast<double>(n);
}

void BM_WallPlain(benchmark::State& s) { run_job(s, without_grading(load("emboss-wall")), "wall_plain"); }
void BM_WallLeaf(benchmark::State& s) { run_job(s, load("emboss-wall"), "wall_leaf"); }
/// The leaf from its 0.25 mm distance grid instead of its exact sections (the earlier method).
void BM_WallLeafGrid(benchmark::State& s) {
  vgrade::io::Job job = load("emboss-wall");
  job.sdf.exact_sections = false;
  run_job(s, job, "wall_leaf_grid");
}
void BM_BenchyPlain(benchmark::State& s) {
  run_job(s, without_grading(load("emboss-benchy")), "benchy_plain");
}
void BM_BenchyLeafRamp(benchmark::State& s) {
  run_job(s, benchy_leaf_and_ramp(), "benchy_leaf_ramp");
}
void BM_BenchyLeafCoarseRamp(benchmark::State& s) {
  run_job(s, benchy_leaf_and_coarse_ramp(), "benchy_leaf_ramp_hull0.8");
}
void BM_BenchyLeafTrilinearRamp(benchmark::State& s) {
  run_job(s, benchy_leaf_and_trilinear_ramp(), "benchy_leaf_ramp_hull0.1_trilinear");
}
void BM_BenchyPlainFine(benchmark::State& s) {
  vgrade::io::Job job = benchy_hull_ramp();
  job.channels.front().fields.clear();
  run_job(s, job, "benchy_plain_fine");
}
void BM_BenchyHullRamp(benchmark::State& s) { run_job(s, benchy_hull_ramp(), "benchy_hull_ramp"); }
void BM_BenchyLeaf(benchmark::State& s) { run_job(s, load("emboss-benchy"), "benchy_leaf"); }
void BM_BenchyLeafHalo(benchmark::State& s) {
  run_job(s, benchy_leaf_and_halo(), "benchy_leaf_halo");
}

BENCHMARK(BM_WallPlain)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WallLeaf)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WallLeafGrid)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_BenchyPlain)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_BenchyPlainFine)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(BM_BenchyHullRamp)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(BM_BenchyLeaf)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_BenchyLeafHalo)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_BenchyLeafRamp)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_BenchyLeafCoarseRamp)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_BenchyLeafTrilinearRamp)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  auto ratio = [](const char* a, const char* b) {
    if (g_seconds.count(a) && g_seconds.count(b))
      std::printf("ratio %s / %s = %.3f (%.3f s vs %.3f s)\n", a, b, g_seconds[a] / g_seconds[b],
                  g_seconds[a], g_seconds[b]);
  };
  ratio("wall_leaf", "wall_plain");
  ratio("wall_leaf_grid", "wall_plain");
  ratio("benchy_leaf", "benchy_plain");
  ratio("benchy_leaf_halo", "benchy_plain");
  ratio("benchy_leaf_ramp", "benchy_plain");
  ratio("benchy_leaf_ramp_hull0.8", "benchy_plain");
  ratio("benchy_leaf_ramp_hull0.1_trilinear", "benchy_plain");
  ratio("benchy_hull_ramp", "benchy_plain_fine");
  benchmark::Shutdown();
  return 0;
}
