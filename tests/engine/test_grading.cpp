#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <random>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "engine/grading.hpp"

using namespace vgrade;

namespace {

/// Channel 0: `inside` within a sphere (centre, radius), `outside` elsewhere.
/// Channel 1: a linear ramp along x (value = x * slope).
class AnalyticSampler : public ChannelSampler {
 public:
  Vec3 centre{50, 0, 0.5};
  double radius = 10.0;
  double inside = 1.5, outside = 1.0;
  double slope = 0.1;
  std::vector<int> kinds{0, 1};  ///< per graded channel: 0 sphere region, 1 ramp
  bool exact_jumps = false;  ///< report the sphere's crossings (as exact sections do)
  bool constant = false;     ///< and say the region channel is constant between them
  std::size_t* samples = nullptr;  ///< counts points sampled, when set
  void jumps(std::size_t channel, Vec3 a, Vec3 b, int, std::vector<double>& t) override {
    if (!exact_jumps || kinds[channel] != 0) return;
    // |a + t·d − c|² = r²
    const Vec3 d = b - a, w = a - centre;
    const double qa = dot(d, d), qb = 2 * dot(d, w), qc = dot(w, w) - radius * radius;
    const double disc = qb * qb - 4 * qa * qc;
    if (qa == 0.0 || disc < 0.0) return;
    for (double r : {(-qb - std::sqrt(disc)) / (2 * qa), (-qb + std::sqrt(disc)) / (2 * qa)})
      if (r >= 0.0 && r <= 1.0) t.push_back(r);
  }
  KnownJumps known_jumps(std::size_t channel) override {
    if (!exact_jumps || kinds[channel] != 0) return KnownJumps::None;
    return constant ? KnownJumps::ExactAndConstant : KnownJumps::Exact;
  }
  void sample(std::size_t channel, std::span<const Vec3> pts, int,
              std::span<double> out) override {
    if (samples) *samples += pts.size();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (kinds[channel] == 0)
        out[i] = length(pts[i] - centre) < radius ? inside : outside;
      else if (kinds[channel] == 1)
        out[i] = pts[i].x * slope;
      else  // 2: flat at 1 up to x = 50, then rising by 0.01 per mm (a clamped formula)
        out[i] = 1.0 + 0.01 * std::max(0.0, pts[i].x - 50.0);
    }
  }
};

Toolpaths line_paths(int layers, int channels) {
  Toolpaths tp;
  tp.channels.add("esp", 1.0);
  if (channels > 1) tp.channels.add("power_w", 0.0);
  for (int l = 0; l < layers; ++l) {
    LayerToolpaths layer;
    layer.index = l;
    layer.height_mm = 1.0;
    layer.z_mm = 1.0 + l;
    layer.channel_count = tp.channels.size();
    std::vector<float> nominal(tp.channels.nominal.begin(), tp.channels.nominal.end());
    const std::vector<Vec2> line{{0, 0}, {30, 0}, {100, 0}};
    layer.add_path(PathKind::Skeleton, false, line, 6.0f, 10.0f, nominal);
    layer.add_path(PathKind::Travel, false, std::vector<Vec2>{{100, 0}, {0, 5}}, 0.0f, 100.0f,
                   nominal);
    const std::vector<Vec2> square{{40, -5}, {60, -5}, {60, 5}, {40, 5}};
    layer.add_path(PathKind::OuterPerimeter, true, square, 6.0f, 10.0f, nominal);
    tp.layers.push_back(std::move(layer));
  }
  return tp;
}

/// One graded channel (schema slot, tolerance) sampled every `step_mm`, nothing else set.
GradeOptions one_channel(std::size_t slot, double tolerance, double step_mm = 0.1) {
  GradeOptions opt;
  opt.channels = {{slot, tolerance, 0.0}};
  opt.sample_step_mm = step_mm;
  return opt;
}

/// The region channel (tolerance 0.05) with a set-point ramp of `ramp_mm` over each jump.
GradeOptions ramp_options(double ramp_mm, double min_segment_mm = 0.0) {
  GradeOptions opt;
  GradedChannel ch{0, 0.05, 0.0};
  ch.ramp_mm = ramp_mm;
  opt.channels = {ch};
  opt.min_segment_mm = min_segment_mm;
  return opt;
}

ChannelSamplerFactory factory(std::vector<int> kinds = {0, 1}) {
  return [kinds] {
    auto s = std::make_unique<AnalyticSampler>();
    s->kinds = kinds;
    return std::unique_ptr<ChannelSampler>(std::move(s));
  };
}

}  // namespace

TEST_CASE("a region splits a segment at its boundary", "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);
  const GradeOptions opt = one_channel(0, 0.01, 0.5);
  GradeReport report;
  const Toolpaths graded = grade_toolpaths(tp, opt, factory(), &report);
  const LayerToolpaths& l = graded.layers[0];
  REQUIRE(l.paths.size() == 3);
  const Path& line = l.paths[0];
  // The sphere of radius 10 at (50, 0, 0.5) cut at z = 0.5: x in [40, 60].
  std::vector<double> xs;
  for (std::uint32_t k = 0; k < line.count; ++k) xs.push_back(l.points[line.first + k].x);
  REQUIRE(xs.size() == 5);  // 0, 30, 40, 60, 100
  CHECK(xs[2] == Approx(40.0).margin(2e-3));
  CHECK(xs[3] == Approx(60.0).margin(2e-3));
  CHECK(l.channel(line.first + 0, 0) == 1.0f);
  CHECK(l.channel(line.first + 1, 0) == 1.0f);
  CHECK(l.channel(line.first + 2, 0) == 1.5f);
  CHECK(l.channel(line.first + 3, 0) == 1.0f);
  // The travel path is untouched.
  CHECK(l.paths[1].count == 2);
  CHECK(report.channels[0].min_value == 1.0);
  CHECK(report.channels[0].max_value == 1.5);
  CHECK(report.channels[0].modulated_length_mm > 20.0);
  // Geometry is unchanged: the total deposition length is the same.
  CHECK(graded.deposition_length_mm() == Approx(tp.deposition_length_mm()).epsilon(1e-12));
}

TEST_CASE("known jumps split exactly, and a channel constant between them samples once each",
          "[engine][grading][sections]") {
  const Toolpaths tp = line_paths(1, 1);
  const GradeOptions opt = one_channel(0, 0.01, 0.5);
  for (const bool constant : {false, true}) {
    INFO((constant ? "constant between jumps" : "jumps merged into the samples"));
    std::size_t samples = 0;
    const ChannelSamplerFactory make = [&] {
      auto s = std::make_unique<AnalyticSampler>();
      s->kinds = {0};
      s->exact_jumps = true;
      s->constant = constant;
      s->samples = &samples;
      return std::unique_ptr<ChannelSampler>(std::move(s));
    };
    GradeReport report;
    const Toolpaths graded = grade_toolpaths(tp, opt, make, &report);
    const LayerToolpaths& l = graded.layers[0];
    const Path& line = l.paths[0];
    REQUIRE(line.count == 5);  // 0, 30, 40, 60, 100
    // Exact, where bisection alone gets within locate_tolerance_mm (test above: 2e-3).
    CHECK(l.points[line.first + 2].x == Approx(40.0).margin(1e-9));
    CHECK(l.points[line.first + 3].x == Approx(60.0).margin(1e-9));
    CHECK(l.channel(line.first + 1, 0) == 1.0f);
    CHECK(l.channel(line.first + 2, 0) == 1.5f);
    CHECK(l.channel(line.first + 3, 0) == 1.0f);
    // The closed square x 40..60, y −5..5 (5 points): the radius-10 circle cuts the sides
    // y = ±5 twice each and touches x = 40 and x = 60 (a double root; no split there).
    CHECK(l.paths[2].count == 5 + 4);
    if (constant) {
      // One sample per interval: 3 on the line, 7 on the square (6 jumps, tangents included).
      CHECK(samples == 3 + 7);
      CHECK(report.samples == samples);
    } else {
      CHECK(samples > 100);  // the 0.5 mm base samples
    }
  }
}

TEST_CASE("lead moves set-point changes earlier along the path", "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);
  GradeOptions opt;
  opt.channels = {{0, 0.01, 2.0}};
  const Toolpaths graded = grade_toolpaths(tp, opt, factory());
  const LayerToolpaths& l = graded.layers[0];
  const Path& line = l.paths[0];
  REQUIRE(line.count == 5);
  CHECK(l.points[line.first + 2].x == Approx(38.0).margin(2e-3));
  CHECK(l.points[line.first + 3].x == Approx(58.0).margin(2e-3));
}

TEST_CASE("pieces shorter than min_segment_mm merge instead of chattering",
          "[engine][grading]") {
  Toolpaths tp = line_paths(1, 1);
  GradeOptions opt = one_channel(0, 0.01);
  opt.min_segment_mm = 25.0;  // longer than the 20 mm region
  GradeReport report;
  const Toolpaths graded = grade_toolpaths(tp, opt, factory(), &report);
  const LayerToolpaths& l = graded.layers[0];
  CHECK(l.paths[0].count == 3);  // no split: 0, 30, 100
  CHECK(report.channels[0].merged_short >= 1);
  for (const Segment& s : segments(l, l.paths[0])) CHECK(l.channel(s.i, 0) == 1.0f);
}

TEST_CASE("continuous fields stay within tolerance with fewer pieces than uniform",
          "[engine][grading]") {
  const Toolpaths tp = line_paths(3, 2);
  const GradeOptions opt = one_channel(1, 0.05, 0.25);
  GradeReport report;
  const Toolpaths graded = grade_toolpaths(tp, opt, factory({1}), &report);
  AnalyticSampler truth;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const LayerToolpaths& l : graded.layers)
    for_each_segment(l, deposition_paths, [&](const Segment& s) {
      for (int i = 0; i < 20; ++i) {
        const Vec2 q = s.a + (s.b - s.a) * u(rng);
        const Vec3 pt{q.x, q.y, 0};
        double v = 0;
        truth.sample(1, std::span<const Vec3>(&pt, 1), 0, std::span<double>(&v, 1));
        CHECK(std::fabs(l.channel(s.i, 1) - v) <= 0.05 + 1e-5);
      }
    });
  CHECK(report.channels[0].max_deviation <= 0.05 + 1e-6);  // + float storage
  CHECK(report.channels[0].pieces > 0);
  CHECK(report.channels[0].pieces <= report.channels[0].uniform_pieces);
}

TEST_CASE("grading is identical serially and in parallel", "[engine][grading]") {
  const Toolpaths tp = line_paths(64, 2);
  GradeOptions opt;
  opt.channels = {{0, 0.01, 0.5}, {1, 0.05, 0.0}};
  opt.min_segment_mm = 0.5;
  Toolpaths one, many;
  {
    ThreadLimit limit(1);
    one = grade_toolpaths(tp, opt, factory());
  }
  many = grade_toolpaths(tp, opt, factory());
  REQUIRE(one.layers.size() == many.layers.size());
  for (std::size_t i = 0; i < one.layers.size(); ++i) {
    CHECK(one.layers[i].points == many.layers[i].points);
    CHECK(one.layers[i].channel_values == many.layers[i].channel_values);
  }
}

TEST_CASE("latency leads by latency times speed", "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);  // line speed 10 mm/s
  GradeOptions opt;
  GradedChannel ch{0, 0.01, 0.5};
  ch.latency_s = 0.25;  // + 2.5 mm at 10 mm/s
  opt.channels = {ch};
  const Toolpaths graded = grade_toolpaths(tp, opt, factory());
  const LayerToolpaths& l = graded.layers[0];
  const Path& line = l.paths[0];
  REQUIRE(line.count == 5);
  CHECK(l.points[line.first + 2].x == Approx(37.0).margin(2e-3));
  CHECK(l.points[line.first + 3].x == Approx(57.0).margin(2e-3));
}

TEST_CASE("a set-point ramp turns a step into a staircase within tolerance steps",
          "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);
  const Toolpaths graded = grade_toolpaths(tp, ramp_options(4.0), factory());
  const LayerToolpaths& l = graded.layers[0];
  const Path& line = l.paths[0];
  // 1.0 → 1.5 in steps of at most 0.1: 5 steps, 4 intermediate pieces per boundary.
  std::vector<float> values;
  for (const Segment& s : segments(l, line)) values.push_back(l.channel(s.i, 0));
  for (std::size_t i = 1; i < values.size(); ++i)
    CHECK(std::fabs(values[i] - values[i - 1]) <= 0.1f + 1e-6f);
  // The ramp starts 2 mm before the boundary at x = 40 and ends 2 mm after it.
  bool found_start = false, found_end = false;
  for (std::uint32_t k = 0; k < line.count; ++k) {
    const double x = l.points[line.first + k].x;
    found_start |= std::fabs(x - 38.0) < 2e-3;
    found_end |= std::fabs(x - 42.0) < 2e-3;
  }
  CHECK(found_start);
  CHECK(found_end);
  CHECK(graded.deposition_length_mm() == Approx(tp.deposition_length_mm()).epsilon(1e-12));
}

TEST_CASE("a set-point ramp keeps its steps at least min_segment_mm long",
          "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);
  // Tolerance alone asks for 4 intermediate steps of 1 mm; 1.5 mm pieces leave room for 2.
  const Toolpaths graded = grade_toolpaths(tp, ramp_options(4.0, 1.5), factory());
  const LayerToolpaths& l = graded.layers[0];
  const Path& line = l.paths[0];
  std::vector<float> values;
  std::vector<double> lengths;
  for (const Segment& s : segments(l, line)) {
    const float v = l.channel(s.i, 0);
    const double len = s.length_mm();
    if (!values.empty() && values.back() == v) {
      lengths.back() += len;  // one piece over a path vertex
    } else {
      values.push_back(v);
      lengths.push_back(len);
    }
  }
  // 1.0, two steps up, 1.5, two steps down, 1.0.
  REQUIRE(values.size() == 7);
  CHECK(values[1] == Approx(1.0 + 0.5 / 3).epsilon(1e-6));
  CHECK(values[2] == Approx(1.0 + 1.0 / 3).epsilon(1e-6));
  CHECK(values[3] == 1.5f);
  for (double len : lengths) CHECK(len >= 1.5 - 1e-9);
  CHECK(lengths[1] == Approx(2.0));
}

TEST_CASE("a set-point ramp survives when its steps fit min_segment_mm exactly",
          "[engine][grading]") {
  // ramp 1 mm centred on x = 40, tolerance asks for 5 steps (1.0 → 1.5 by 0.1): with
  // min_segment 0.25 (exactly 4 fit in the 1 mm) or 0.2 (5 fit) every intermediate step must
  // stay, at least min_segment_mm long.
  const Toolpaths tp = line_paths(1, 1);
  for (const double min_seg : {0.2, 0.25, 1.0 / 3.0, 0.5}) {
    INFO("min_segment_mm " << min_seg);
    const Toolpaths graded = grade_toolpaths(tp, ramp_options(1.0, min_seg), factory());
    const LayerToolpaths& l = graded.layers[0];
    const Path& line = l.paths[0];
    std::size_t intermediate = 0;
    for (const Segment& s : segments(l, line)) {
      const float v = l.channel(s.i, 0);
      if (v > 1.0f && v < 1.5f) {
        ++intermediate;
        CHECK(s.length_mm() > min_seg - 1e-9);
      }
    }
    // Up and down: the steps that fit strictly, on both sides.
    const double fit = std::floor(1.0 / min_seg * (1.0 - 1e-9));
    CHECK(intermediate == 2 * static_cast<std::size_t>(std::min(4.0, fit)));
  }
}

TEST_CASE("a flat stretch keeps its exact value up to where the field leaves it",
          "[engine][grading]") {
  const Toolpaths tp = line_paths(1, 1);
  const GradeOptions opt = one_channel(0, 0.01, 0.5);
  GradeReport report;
  const Toolpaths graded = grade_toolpaths(tp, opt, factory({2}), &report);
  const LayerToolpaths& l = graded.layers[0];
  const Path& line = l.paths[0];
  // Every piece that ends before the rise (x <= 50) is exactly nominal, not 1.01; the first
  // change comes where the field reaches 1 + tol, at x = 51.
  bool changed = false;
  for (const Segment& s : segments(l, line)) {
    const float v = l.channel(s.i, 0);
    if (s.b.x <= 50.0 + 1e-9) CHECK(v == 1.0f);
    if (!changed && v != 1.0f) {
      changed = true;
      CHECK(s.a.x == Approx(51.0).margin(0.05));
    }
  }
  CHECK(changed);
  CHECK(report.channels[0].max_deviation <= 0.01 + 1e-6);  // + float storage
}

TEST_CASE("a cancelled grade throws Cancelled and returns nothing half-graded",
          "[engine][grading]") {
  const Toolpaths tp = line_paths(8, 1);
  const GradeOptions opt = one_channel(0, 0.01);
  std::atomic<int> calls{0};
  // Cancel after the third layer: the grader must not hand back a mix of graded and
  // ungraded layers (a writer would emit it as if it were graded).
  const ProgressFn stop_late = [&](std::string_view, double) { return ++calls < 3; };
  CHECK_THROWS_AS(grade_toolpaths(tp, opt, factory(), nullptr, stop_late), Cancelled);
  const Toolpaths graded = grade_toolpaths(tp, opt, factory());
  CHECK(graded.segment_count() > tp.segment_count());
}
