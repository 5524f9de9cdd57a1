// Mesh → SDF build times and SDF / channel sampling rates over benchy_80k.stl.
// The cached rate (one SdfGrid::Accessor reused) is reported next to an uncached baseline
// (fresh OpenVDB accessor + BoxSampler per sample) over the same points in the same run.
// Models: $VGRADE_MODELS_DIR or ../shared/models next to the source tree.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <vector>

#include "engine/slicer.hpp"
#include "fields/field_set.hpp"
#include "fields/planar_region.hpp"
#include "fields/sdf_grid.hpp"
#include "io/mesh_reader.hpp"

using namespace vgrade;
using namespace vgrade::fields;

namespace {

std::filesystem::path models_dir() {
  if (const char* env = std::getenv("VGRADE_MODELS_DIR")) return env;
  return std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "shared" / "models";
}

const TriangleMesh& benchy() {
  static const TriangleMesh m = io::read_mesh(models_dir() / "benchy_80k.stl");
  return m;
}

const SdfGrid& benchy_sdf() {
  static const SdfGrid g = [] {
    SdfSettings st;
    st.voxel_mm = 0.5;
    return build_sdf(benchy(), st, "benchy");
  }();
  return g;
}

// Toolpath-like points: short random walks (0.05 mm steps) starting at mesh vertices, so
// consecutive points are close and mostly inside the band.
const std::vector<Vec3>& walk_points() {
  static const std::vector<Vec3> pts = [] {
    std::mt19937 rng(42);
    std::uniform_int_distribution<std::size_t> pick(0, benchy().vertices.size() - 1);
    std::normal_distribution<double> step(0.0, 0.03);
    std::vector<Vec3> out;
    out.reserve(1 << 20);
    Vec3 p{};
    for (std::size_t i = 0; i < (1u << 20); ++i) {
      if (i % 2000 == 0) p = benchy().vertices[pick(rng)];
      p = p + Vec3{step(rng), step(rng), step(rng)};
      out.push_back(p);
    }
    return out;
  }();
  return pts;
}

const std::vector<Vec3>& scattered_points() {
  static const std::vector<Vec3> pts = [] {
    std::mt19937 rng(43);
    const BBox3 b = benchy().bbox();
    std::uniform_real_distribution<double> ux(b.min.x, b.max.x), uy(b.min.y, b.max.y),
        uz(b.min.z, b.max.z);
    std::vector<Vec3> out(1 << 20);
    for (auto& p : out) p = {ux(rng), uy(rng), uz(rng)};
    return out;
  }();
  return pts;
}

void BM_SdfBuildBenchy(benchmark::State& state) {
  SdfSettings st;
  st.voxel_mm = static_cast<double>(state.range(0)) / 1000.0;
  benchy();
  SdfBuildReport rep;
  for (auto _ : state) {
    SdfGrid g = build_sdf(benchy(), st, "benchy", &rep);
    benchmark::DoNotOptimize(g);
  }
  state.counters["voxel_mm"] = st.voxel_mm;
  state.counters["active_voxels"] = static_cast<double>(rep.active_voxels);
  state.counters["MiB"] = static_cast<double>(rep.memory_bytes) / (1 << 20);
}
BENCHMARK(BM_SdfBuildBenchy)->Arg(500)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(3)
    ->UseRealTime()->MeasureProcessCPUTime();

// The open-mesh path: unsigned distance + 6-ray vote + signed flood fill (10 faces removed).
void BM_SdfBuildBenchyHoled(benchmark::State& state) {
  SdfSettings st;
  st.voxel_mm = static_cast<double>(state.range(0)) / 1000.0;
  TriangleMesh holed = benchy();
  for (int i = 0; i < 10; ++i) holed.faces.erase(holed.faces.begin() + 7919 * i);
  SdfBuildReport rep;
  for (auto _ : state) {
    SdfGrid g = build_sdf(holed, st, "holed", &rep);
    benchmark::DoNotOptimize(g);
  }
  state.counters["active_voxels"] = static_cast<double>(rep.active_voxels);
}
BENCHMARK(BM_SdfBuildBenchyHoled)->Arg(500)->Arg(100)->Unit(benchmark::kMillisecond)
    ->Iterations(1)->UseRealTime()->MeasureProcessCPUTime();

// Read + build, comparable with `vdb_tool -read benchy.stl -mesh2ls voxel=... width=3`
// (which also writes the file).
void BM_ReadAndSdfBuildBenchy(benchmark::State& state) {
  SdfSettings st;
  st.voxel_mm = static_cast<double>(state.range(0)) / 1000.0;
  for (auto _ : state) {
    const TriangleMesh m = io::read_mesh(models_dir() / "benchy_80k.stl");
    SdfGrid g = build_sdf(m, st, "benchy");
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_ReadAndSdfBuildBenchy)->Arg(500)->Arg(100)->Unit(benchmark::kMillisecond)
    ->Iterations(3)->UseRealTime()->MeasureProcessCPUTime();

void BM_SdfSampleCached(benchmark::State& state) {
  const SdfGrid& g = benchy_sdf();
  const auto& pts = state.range(0) ? walk_points() : scattered_points();
  std::vector<double> out(pts.size());
  for (auto _ : state) {
    SdfGrid::Accessor acc(g);
    acc.sample(pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}
BENCHMARK(BM_SdfSampleCached)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

/// The exact reading (nearest triangles) on the same grid and points, against BM_SdfSampleCached.
void BM_SdfDistanceExact(benchmark::State& state) {
  const SdfGrid& g = benchy_sdf();
  const auto& pts = state.range(0) ? walk_points() : scattered_points();
  std::vector<double> out(pts.size());
  for (auto _ : state) {
    SdfGrid::Accessor acc(g);
    acc.distance(pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}
BENCHMARK(BM_SdfDistanceExact)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_SdfSampleUncached(benchmark::State& state) {
  const SdfGrid& g = benchy_sdf();
  const auto& pts = state.range(0) ? walk_points() : scattered_points();
  std::vector<double> out(pts.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < pts.size(); ++i) out[i] = g.sample_uncached(pts[i]);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}
BENCHMARK(BM_SdfSampleUncached)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

const FieldSet& benchy_fields() {
  static const FieldSet set = [] {
    ChannelSpec ramp_ch;
    ramp_ch.name = "esp";
    ramp_ch.nominal = 1.0;
    RampField ramp;
    ramp.d_from_mm = -1.0;
    ramp.d_to_mm = 0.0;
    ramp.value_from = 1.0;
    ramp.value_to = 0.6;
    ramp.continuity = Continuity::Smoothstep;
    ramp_ch.fields = {{"", ramp}};
    ChannelSpec expr_ch;
    expr_ch.name = "power_w";
    expr_ch.nominal = 200.0;
    expr_ch.fields = {{"", ExpressionField{"200 + 20 * clamp(d, -1, 1) + layer * 0.1", {}}}};
    SdfSettings st;
    st.voxel_mm = 0.5;
    return build_field_set({ramp_ch, expr_ch}, {{"benchy", &benchy()}}, st, "benchy");
  }();
  return set;
}

void BM_ChannelSample(benchmark::State& state) {
  const FieldSet& set = benchy_fields();
  const auto& pts = walk_points();
  std::vector<double> out(pts.size());
  Sampler sampler(set);
  for (auto _ : state) {
    set.sample(static_cast<std::size_t>(state.range(0)), pts, 10, out, sampler);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
  state.SetLabel(state.range(0) == 0 ? "ramp" : "expression");
}
BENCHMARK(BM_ChannelSample)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

// Exact sections (PlanarRegion) on Benchy's own cross-section at z = 10 mm (a large, detailed
// section: hull, cabin walls, holes): point-in-region and segment-crossing queries per second,
// one core. Points uniform over the section's box; segments 0.5-20 mm long (toolpath-like).
const PlanarRegion& benchy_section() {
  static const PlanarRegion r = [] {
    const std::vector<double> planes{10.0};
    return PlanarRegion(slice_at_planes(benchy(), planes, 2.0).polygons.at(0));
  }();
  return r;
}

void BM_SectionContains(benchmark::State& state) {
  const PlanarRegion& r = benchy_section();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(0, 60), uy(0, 31);
  std::vector<Vec2> pts(4096);
  for (Vec2& p : pts) p = {ux(rng), uy(rng)};
  std::size_t inside = 0;
  for (auto _ : state)
    for (const Vec2& p : pts) inside += r.contains(p) ? 1 : 0;
  benchmark::DoNotOptimize(inside);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * pts.size()));
  state.counters["edges"] = static_cast<double>(r.edge_count());
}
BENCHMARK(BM_SectionContains);

void BM_SectionCrossings(benchmark::State& state) {
  const PlanarRegion& r = benchy_section();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> ux(0, 60), uy(0, 31), len(0.5, 20), ang(0, 6.283);
  std::vector<std::pair<Vec2, Vec2>> segs(4096);
  for (auto& [a, b] : segs) {
    a = {ux(rng), uy(rng)};
    const double l = len(rng), t = ang(rng);
    b = {a.x + l * std::cos(t), a.y + l * std::sin(t)};
  }
  std::vector<double> t;
  std::size_t hits = 0;
  for (auto _ : state)
    for (const auto& [a, b] : segs) {
      t.clear();
      r.crossings(a, b, t);
      hits += t.size();
    }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * segs.size()));
  state.counters["edges"] = static_cast<double>(r.edge_count());
}
BENCHMARK(BM_SectionCrossings);

BENCHMARK_MAIN();
