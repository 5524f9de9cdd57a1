// The grader's accounting: deviations measured on the emitted pieces, their causes, and the
// merging of short pieces (engine/grading_accounting.hpp, engine/grading_pieces.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "engine/grading.hpp"
#include "engine/grading_accounting.hpp"
#include "engine/grading_pieces.hpp"
#include "engine/grading_sampling.hpp"

using namespace vgrade;
using namespace vgrade::grading;

namespace {

/// A straight path along x from 0 to `length_mm` on one layer.
Toolpaths straight_path(double length_mm, double nominal) {
  Toolpaths tp;
  tp.channels.add("power_w", nominal);
  LayerToolpaths layer;
  layer.index = 0;
  layer.height_mm = 1.0;
  layer.z_mm = 1.0;
  layer.channel_count = 1;
  const std::vector<float> values{static_cast<float>(nominal)};
  layer.add_path(PathKind::Infill, false, std::vector<Vec2>{{0, 0}, {length_mm, 0}}, 1.0f, 10.0f,
                 values);
  tp.layers.push_back(std::move(layer));
  return tp;
}

/// value = f(x) for an arbitrary function of x.
class FunctionSampler : public ChannelSampler {
 public:
  explicit FunctionSampler(std::function<double(double)> f) : f_(std::move(f)) {}
  void sample(std::size_t, std::span<const Vec3> pts, int, std::span<double> out) override {
    for (std::size_t i = 0; i < pts.size(); ++i) out[i] = f_(pts[i].x);
  }

 private:
  std::function<double(double)> f_;
};

ChannelSamplerFactory function_factory(std::function<double(double)> f) {
  return [f] { return std::make_unique<FunctionSampler>(f); };
}

/// Independent re-sampling of the emitted path: the length within `tol` of f, measured on
/// `n` points per mm.
double dense_within(const Toolpaths& graded, const std::function<double(double)>& f, double tol,
                    double& worst, int n = 2000) {
  double within = 0.0;
  worst = 0.0;
  const LayerToolpaths& l = graded.layers[0];
  for_each_segment(l, deposition_paths, [&](const Segment& s) {
    const double len = s.length_mm();
    const int k = std::max(1, static_cast<int>(len * n));
    for (int i = 0; i < k; ++i) {
      const double x = s.a.x + (s.b.x - s.a.x) * (i + 0.5) / k;
      const double d = std::fabs(l.channel(s.i, 0) - f(x));
      worst = std::max(worst, d);
      if (d <= tol * (1 + 1e-6)) within += len / k;
    }
  });
  return within;
}

}  // namespace

TEST_CASE("deviation is measured exactly against a linear reference", "[engine][grading]") {
  Reference ref;
  const std::vector<Sample> samples{{0.0, 0.0}, {10.0, 10.0}};
  ref.from_samples(samples, 10.0, 1e-3);
  // One piece at 5 over a ramp 0..10: |v − 5| ≤ 1 on [4, 6].
  const std::vector<Piece> pieces{{0.0, 10.0, 5.0, false}};
  const Deviation d = measure_deviation(ref, pieces, 1.0);
  CHECK(d.length_mm == Approx(10.0));
  CHECK(d.within_mm == Approx(2.0));
  CHECK(d.within_2x_mm == Approx(4.0));
  CHECK(d.max == Approx(5.0));
  double at = -1;
  CHECK(steepest_gradient(ref, 0.0, &at) == Approx(1.0));
  CHECK(at == Approx(5.0));
}

TEST_CASE("a short piece in a steep ramp is split between its neighbours",
          "[engine][grading]") {
  // Ramp of slope 1 over [0, 4]; pieces 0.75 on [0, 1.5), 2.0 on [1.5, 2.5), 3.25 on
  // [2.5, 4) fit it within 0.75; the middle one is shorter than min_segment_mm 1.2. Any cut
  // leaves its whole span out of tolerance; merging it whole into a neighbour leaves 1.75 of
  // deviation, the cut at 2.0 only 1.25, and both neighbours keep their values.
  Reference ref;
  const std::vector<Sample> samples{{0.0, 0.0}, {4.0, 4.0}};
  ref.from_samples(samples, 4.0, 1e-3);
  std::vector<Piece> pieces{{0.0, 1.5, 0.75, false}, {1.5, 2.5, 2.0, false}, {2.5, 4.0, 3.25, false}};
  CHECK(measure_deviation(ref, pieces, 0.75).max == Approx(0.75));
  CHECK(merge_short(1.2, 0.75, ref, pieces) == 1);
  REQUIRE(pieces.size() == 2);
  CHECK(pieces[0].value == 0.75);
  CHECK(pieces[1].value == 3.25);
  CHECK(pieces[0].s1 == Approx(2.0));
  CHECK(pieces[1].s0 == pieces[0].s1);
  const Deviation d = measure_deviation(ref, pieces, 0.75);
  CHECK(d.max == Approx(1.25));
  CHECK(d.out_mm() == Approx(1.0));
}

TEST_CASE("merging never moves an exactly nominal stretch off nominal", "[engine][grading]") {
  // Nominal 0 up to 10, then a 0.3 mm blip at 5, then nominal again.
  Reference ref;
  std::vector<Piece> exact{{0.0, 10.0, 0.0, true}, {10.0, 10.3, 5.0, true}, {10.3, 20.0, 0.0, false}};
  ref.from_pieces(exact);
  std::vector<Piece> pieces = exact;
  CHECK(merge_short(1.0, 0.01, ref, pieces) == 1);
  REQUIRE(pieces.size() == 1);
  CHECK(pieces[0].value == 0.0);
  CHECK(pieces[0].s0 == 0.0);
  CHECK(pieces[0].s1 == 20.0);
}

TEST_CASE("merge_short leaves no piece shorter than min_segment_mm (random pieces)",
          "[engine][grading]") {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> len(0.01, 2.0), val(0.0, 100.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Piece> pieces;
    std::vector<Sample> samples;
    double s = 0.0;
    const int n = 2 + trial % 60;
    for (int i = 0; i < n; ++i) {
      const double l = len(rng), v = std::round(val(rng) / 10.0) * 10.0;
      pieces.push_back({s, s + l, v, false});
      samples.push_back({s, v});
      samples.push_back({s + 0.999 * l, v});
      s += l;
    }
    Reference ref;
    ref.from_samples(samples, s, 1e-3);
    const double min_seg = 0.5;
    merge_short(min_seg, 5.0, ref, pieces);
    REQUIRE(!pieces.empty());
    CHECK(pieces.front().s0 == 0.0);
    CHECK(pieces.back().s1 == Approx(s));
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (pieces.size() > 1) CHECK(pieces[i].s1 - pieces[i].s0 >= min_seg);
      if (i > 0) {
        CHECK(pieces[i].s0 == pieces[i - 1].s1);
        CHECK(pieces[i].value != pieces[i - 1].value);
      }
    }
  }
}

TEST_CASE("the report's deviation is the emitted one, checked by dense re-sampling",
          "[engine][grading]") {
  // A smoothstep from 800 to 1400 over 4 mm (up to 225 per mm), as in graded-power.
  const auto f = [](double x) {
    const double t = std::clamp((x - 10.0) / 4.0, 0.0, 1.0);
    return 800.0 + 600.0 * t * t * (3.0 - 2.0 * t);
  };
  const Toolpaths tp = straight_path(30.0, 800.0);
  for (double min_seg : {0.0, 0.5, 2.0}) {
    GradeOptions opt;
    GradedChannel ch;
    ch.tolerance = 10.0;
    ch.quantum = 1.0;  // written with 0 decimals
    opt.channels = {ch};
    opt.sample_step_mm = 0.05;
    opt.min_segment_mm = min_seg;
    GradeReport report;
    const Toolpaths graded = grade_toolpaths(tp, opt, function_factory(f), &report);
    const ChannelGradeStats& s = report.channels[0];
    double worst = 0.0;
    const double within = dense_within(graded, f, 10.0, worst);
    INFO("min_segment_mm " << min_seg);
    CHECK(s.graded_length_mm == Approx(30.0));
    // The grader's reference is the interpolated samples: agreement within 1 % of the path.
    CHECK(std::fabs(s.within_tolerance_mm - within) <= 0.01 * 30.0);
    CHECK(s.max_deviation == Approx(worst).margin(1.0));
    CHECK(s.out_of_tolerance_mm.total() == Approx(30.0 - s.within_tolerance_mm).margin(1e-6));
    if (min_seg == 0.0) {
      CHECK(s.within_tolerance_mm == Approx(30.0));
      CHECK(s.max_deviation <= 10.0 + 1e-6);
    }
    if (min_seg == 2.0) {
      // 2 mm pieces cannot follow 225 per mm within ±10: the merges are what is out.
      CHECK(s.within_tolerance_mm < 29.0);
      CHECK(s.out_of_tolerance_mm.min_segment > 0.5);
      CHECK(s.steepest_gradient == Approx(225.0).margin(2.0));
    }
    // Written values are whole numbers (the quantum).
    const LayerToolpaths& l = graded.layers[0];
    for_each_segment(l, deposition_paths, [&](const Segment& seg) {
      const double v = l.channel(seg.i, 0);
      CHECK(std::fabs(v - std::round(v)) < 1e-3);
    });
  }
}

TEST_CASE("lead is accounted as the cause of the path it moves off the field",
          "[engine][grading]") {
  // A step from 0 to 10 at x = 15; a lead of 2 mm writes the change at 13.
  const auto f = [](double x) { return x < 15.0 ? 0.0 : 10.0; };
  const Toolpaths tp = straight_path(30.0, 0.0);
  GradeOptions opt;
  GradedChannel ch;
  ch.tolerance = 0.5;
  ch.lead_mm = 2.0;
  opt.channels = {ch};
  GradeReport report;
  grade_toolpaths(tp, opt, function_factory(f), &report);
  const ChannelGradeStats& s = report.channels[0];
  CHECK(s.out_of_tolerance_mm.lead == Approx(2.0).margin(0.01));
  CHECK(s.out_of_tolerance_mm.min_segment == Approx(0.0).margin(1e-9));
  CHECK(s.max_deviation == Approx(10.0));
  CHECK(s.max_deviation_at.layer == 0);
  // The jump is located to 1e-3 mm.
  CHECK(s.max_deviation_at.point.x >= 13.0 - 2e-3);
  CHECK(s.max_deviation_at.point.x <= 15.0 + 2e-3);
}

TEST_CASE("the steepest gradient is found where the bisection resolves the field as steps",
          "[engine][grading]") {
  // 100 per mm with a tolerance of 0.01: neighbours 1e-3 mm apart still differ by 0.1, so the
  // grader sees steps; the windowed estimate still finds the slope. A jump is no gradient.
  const auto ramp = [](double x) { return 100.0 * std::clamp(x - 10.0, 0.0, 5.0); };
  const auto jump = [](double x) { return x < 10.0 ? 0.0 : 5.0; };
  const Toolpaths tp = straight_path(30.0, 0.0);
  GradeOptions opt;
  GradedChannel ch;
  ch.tolerance = 0.01;
  opt.channels = {ch};
  opt.sample_step_mm = 0.1;
  GradeReport a, b;
  grade_toolpaths(tp, opt, function_factory(ramp), &a);
  grade_toolpaths(tp, opt, function_factory(jump), &b);
  CHECK(a.channels[0].steepest_gradient == Approx(100.0).epsilon(0.05));
  CHECK(b.channels[0].steepest_gradient == 0.0);
}

TEST_CASE("a grade past its piece budget is refused, ramps counted before they are built",
          "[engine][grading]") {
  const auto steps = [](double x) { return std::floor(x); };  // a jump every mm
  const Toolpaths tp = straight_path(30.0, 0.0);
  GradeOptions opt;
  GradedChannel ch;
  ch.tolerance = 1e-9;
  ch.ramp_mm = 1000.0;  // a million steps per jump
  opt.channels = {ch};
  opt.max_pieces = 100000;
  CHECK_THROWS_AS(grade_toolpaths(tp, opt, function_factory(steps)), GradeBudgetExceeded);
  opt.channels[0].ramp_mm = 0.0;
  opt.channels[0].tolerance = 0.1;
  CHECK_NOTHROW(grade_toolpaths(tp, opt, function_factory(steps)));
  opt.max_pieces = 10;  // 30 pieces needed
  CHECK_THROWS_AS(grade_toolpaths(tp, opt, function_factory(steps)), GradeBudgetExceeded);
}
