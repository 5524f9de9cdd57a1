// G-code writing throughput: moves per second for a synthetic 1 M-segment job in each dialect,
// against a naive iostream-formatting writer of the same ded-esp lines in the same run.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <ostream>
#include <random>
#include <streambuf>
#include <string>

#include "engine/toolpath.hpp"
#include "io/gcode_reader.hpp"
#include "io/gcode_writer.hpp"

using namespace vgrade;

namespace {

/// Counts bytes and drops them, so the benchmark measures formatting, not the disk.
class CountingBuf : public std::streambuf {
 public:
  std::size_t bytes = 0;

 protected:
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) ++bytes;
    return c;
  }
  std::streamsize xsputn(const char*, std::streamsize n) override {
    bytes += static_cast<std::size_t>(n);
    return n;
  }
};

/// 100 layers × 100 wavy closed loops × 100 segments = 1,000,000 deposition segments, with
/// graded esp and power values and a width change every 10 segments.
const Toolpaths& synthetic_job() {
  static const Toolpaths job = [] {
    Toolpaths tp;
    tp.channels.add("esp", 1.0);
    tp.channels.add("power_w", 500.0);
    std::mt19937 rng(42u);
    std::uniform_real_distribution<double> jitter(-0.05, 0.05);
    std::vector<Vec2> pts(100);
    const std::vector<float> ch{1.0f, 500.0f};
    for (int l = 0; l < 100; ++l) {
      LayerToolpaths layer;
      layer.index = l;
      layer.height_mm = 0.8;
      layer.z_mm = 0.8 * (l + 1);
      layer.channel_count = 2;
      for (int p = 0; p < 100; ++p) {
        const double cx = 20.0 * (p % 10), cy = 20.0 * (p / 10), r = 4.0 + 0.01 * l;
        for (int k = 0; k < 100; ++k) {
          const double a = 2 * M_PI * k / 100.0;
          pts[static_cast<std::size_t>(k)] = {cx + (r + jitter(rng)) * std::cos(a),
                                              cy + (r + jitter(rng)) * std::sin(a)};
        }
        layer.add_path(p % 3 == 0 ? PathKind::OuterPerimeter : PathKind::Infill, true, pts,
                       1.2f, 10.0f, ch);
      }
      for (std::size_t i = 0; i < layer.points.size(); ++i) {
        layer.channel_values[i * 2] = 1.0f + 0.01f * static_cast<float>(i % 50);
        layer.channel_values[i * 2 + 1] = 400.0f + static_cast<float>(i % 200);
        if (i % 10 == 0) layer.width_mm[i] = 1.0f + 0.02f * static_cast<float>(i % 7);
      }
      tp.layers.push_back(std::move(layer));
    }
    return tp;
  }();
  return job;
}

void run_writer(benchmark::State& state, io::GcodeDialect dialect) {
  const Toolpaths& tp = synthetic_job();
  io::GcodeOptions opt;
  opt.dialect = dialect;
  std::size_t bytes = 0;
  for (auto _ : state) {
    CountingBuf buf;
    std::ostream os(&buf);
    io::write_gcode(tp, opt, os);
    bytes = buf.bytes;
    benchmark::DoNotOptimize(bytes);
  }
  const auto moves = static_cast<double>(tp.segment_count());
  state.SetItemsProcessed(static_cast<std::int64_t>(moves) * state.iterations());
  state.counters["moves_per_s"] =
      benchmark::Counter(moves, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

void BM_write_gcode_ded_esp(benchmark::State& s) { run_writer(s, io::GcodeDialect::DedEsp); }
void BM_write_gcode_laser_power(benchmark::State& s) {
  run_writer(s, io::GcodeDialect::LaserPower);
}
void BM_write_gcode_marlin(benchmark::State& s) { run_writer(s, io::GcodeDialect::Marlin); }

/// The baseline: the same ded-esp move lines through iostream formatting of every number.
void BM_naive_iostream_ded_esp(benchmark::State& state) {
  const Toolpaths& tp = synthetic_job();
  for (auto _ : state) {
    CountingBuf buf;
    std::ostream os(&buf);
    os << std::fixed;
    double last_feed = -1;
    for (const LayerToolpaths& layer : tp.layers) {
      os << ";LAYER:" << layer.index << '\n';
      for (const Path& path : layer.paths) {
        const Vec3 s = tp.to_machine.apply(
            {layer.points[path.first].x, layer.points[path.first].y, layer.z_mm});
        os << std::setprecision(3) << "G0 X" << s.x << " Y" << s.y << " Z" << s.z << '\n'
           << "M3\n";
        for (const Segment& seg : segments(layer, path)) {
          const std::size_t i = seg.i;
          const Vec3 p = tp.to_machine.apply({seg.b.x, seg.b.y, layer.z_mm});
          os << std::setprecision(3) << "G1 X" << p.x << " Y" << p.y << " Z" << p.z;
          const double feed = layer.speed_mm_s[i] * 60.0;
          if (feed != last_feed) {
            os << std::setprecision(0) << " F" << feed;
            last_feed = feed;
          }
          os << std::setprecision(2) << " ESP" << layer.channel(i, 0) << '\n';
        }
        os << "M5\n";
      }
    }
    benchmark::DoNotOptimize(buf.bytes);
  }
  const auto moves = static_cast<double>(tp.segment_count());
  state.SetItemsProcessed(static_cast<std::int64_t>(moves) * state.iterations());
  state.counters["moves_per_s"] =
      benchmark::Counter(moves, benchmark::Counter::kIsIterationInvariantRate);
}

/// Re-parsing the ded-esp program (what tests and reports do).
void BM_parse_gcode_ded_esp(benchmark::State& state) {
  const std::string text = io::gcode_to_string(synthetic_job(), io::GcodeOptions{});
  std::size_t moves = 0;
  for (auto _ : state) {
    const io::GcodeProgram program = io::parse_gcode(text);
    moves = io::deposition_move_count(program);
    benchmark::DoNotOptimize(moves);
  }
  state.counters["moves_per_s"] =
      benchmark::Counter(static_cast<double>(moves), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_write_gcode_ded_esp)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_write_gcode_laser_power)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_write_gcode_marlin)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_naive_iostream_ded_esp)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_parse_gcode_ded_esp)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// Prints the speed-up of the ded-esp writer over the iostream baseline after the table.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const auto it = r.counters.find("moves_per_s");
      if (it == r.counters.end()) continue;
      const std::string name = r.benchmark_name();
      rate_[name.substr(0, name.find('/'))] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto fast = rate_.find("BM_write_gcode_ded_esp");
    const auto slow = rate_.find("BM_naive_iostream_ded_esp");
    if (fast != rate_.end() && slow != rate_.end() && slow->second > 0)
      std::printf(
          "ded-esp writer: %.2f M moves/s, iostream baseline: %.2f M moves/s, ratio %.2fx\n",
          fast->second / 1e6, slow->second / 1e6, fast->second / slow->second);
  }

 private:
  std::map<std::string, double> rate_;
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
