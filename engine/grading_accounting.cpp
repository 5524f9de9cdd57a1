#include "engine/grading_accounting.hpp"

#include <algorithm>
#include <cmath>

#include "engine/grading_sampling.hpp"

namespace vgrade::grading {

void Reference::from_samples(std::span<const Sample> samples, double total, double jump_gap_mm) {
  segments_.clear();
  if (samples.empty()) {
    segments_.push_back({0.0, total, 0.0, 0.0});
    return;
  }
  if (samples.front().s > 0.0)
    segments_.push_back({0.0, samples.front().s, samples.front().v, samples.front().v});
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const Sample a = samples[i - 1], b = samples[i];
    if (!(b.s > a.s)) continue;
    if (b.s - a.s <= jump_gap_mm && a.v != b.v) {
      const double m = 0.5 * (a.s + b.s);
      segments_.push_back({a.s, m, a.v, a.v});
      segments_.push_back({m, b.s, b.v, b.v});
    } else {
      segments_.push_back({a.s, b.s, a.v, b.v});
    }
  }
  const Sample last = samples.back();
  if (last.s < total) segments_.push_back({last.s, total, last.v, last.v});
  if (segments_.empty()) segments_.push_back({0.0, total, last.v, last.v});
}

void Reference::from_pieces(std::span<const Piece> pieces) {
  segments_.clear();
  for (const Piece& p : pieces)
    if (p.s1 > p.s0) segments_.push_back({p.s0, p.s1, p.value, p.value});
  if (segments_.empty() && !pieces.empty())
    segments_.push_back({pieces.front().s0, pieces.back().s1, pieces.front().value,
                         pieces.front().value});
}

std::size_t Reference::find(double s) const {
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), s,
                                   [](double x, const RefSegment& r) { return x < r.s1; });
  return static_cast<std::size_t>(it - segments_.begin());
}

double length_within(double d0, double d1, double len, double bound) {
  if (d0 == d1) return std::fabs(d0) <= bound ? len : 0.0;
  double t0 = (-bound - d0) / (d1 - d0), t1 = (bound - d0) / (d1 - d0);
  if (t0 > t1) std::swap(t0, t1);
  return (std::clamp(t1, 0.0, 1.0) - std::clamp(t0, 0.0, 1.0)) * len;
}

Deviation measure_deviation(const Reference& ref, std::span<const Piece> pieces,
                            double tolerance) {
  Deviation d;
  const auto segs = ref.segments();
  std::size_t k = 0;
  for (const Piece& p : pieces) {
    if (!(p.s1 > p.s0)) continue;
    const double slack = 1e-7 * std::max(1.0, std::fabs(p.value));
    while (k < segs.size() && segs[k].s1 <= p.s0) ++k;
    for (std::size_t j = k; j < segs.size() && segs[j].s0 < p.s1; ++j) {
      const RefSegment& r = segs[j];
      const double a = std::max(p.s0, r.s0), b = std::min(p.s1, r.s1);
      if (!(b > a)) continue;
      const double len = r.s1 - r.s0;
      const auto at = [&](double s) {
        return len > 0.0 ? r.v0 + (r.v1 - r.v0) * std::clamp((s - r.s0) / len, 0.0, 1.0) : r.v0;
      };
      const double da = at(a) - p.value, db = at(b) - p.value;
      d.length_mm += b - a;
      d.within_mm += length_within(da, db, b - a, tolerance + slack);
      d.within_2x_mm += length_within(da, db, b - a, 2.0 * tolerance + slack);
      if (std::fabs(da) > d.max) {
        d.max = std::fabs(da);
        d.max_s = a;
      }
      if (std::fabs(db) > d.max) {
        d.max = std::fabs(db);
        d.max_s = b;
      }
    }
  }
  return d;
}

double steepest_gradient(const Reference& ref, double window_mm, double* at_s) {
  double g = 0.0;
  const auto raise = [&](double slope, double s) {
    if (slope > g) {
      g = slope;
      if (at_s) *at_s = s;
    }
  };
  const auto segs = ref.segments();
  for (const RefSegment& r : segs)
    if (r.linear() && r.s1 > r.s0) raise(std::fabs(r.v1 - r.v0) / (r.s1 - r.s0), 0.5 * (r.s0 + r.s1));
  if (!(window_mm > 0.0) || segs.empty()) return g;
  const double total = segs.back().s1;
  const auto value_at = [&](double s) {
    const RefSegment& r = segs[std::min(ref.find(s), segs.size() - 1)];
    const double len = r.s1 - r.s0;
    return len > 0.0 ? r.v0 + (r.v1 - r.v0) * std::clamp((s - r.s0) / len, 0.0, 1.0) : r.v0;
  };
  std::size_t k = 0;
  for (double w0 = 0.0; w0 < total; w0 += window_mm) {
    const double w1 = std::min(total, w0 + window_mm);
    // The largest step strictly inside the window.
    double biggest = 0.0;
    while (k + 1 < segs.size() && segs[k].s1 <= w0) ++k;
    for (std::size_t j = k; j + 1 < segs.size() && segs[j].s1 <= w1; ++j)
      biggest = std::max(biggest, std::fabs(segs[j + 1].v0 - segs[j].v1));
    const double change = std::fabs(value_at(w1) - value_at(w0));
    if (change > 0.0 && biggest <= 0.5 * change && w1 > w0)
      raise(change / (w1 - w0), 0.5 * (w0 + w1));
  }
  return g;
}

}  // namespace vgrade::grading
