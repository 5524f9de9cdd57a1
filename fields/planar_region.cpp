#include "fields/planar_region.hpp"

#include <algorithm>
#include <cmath>

namespace vgrade::fields {

PlanarRegion::PlanarRegion(const ExPolygons& region) {
  auto add_ring = [this](const Polygon& ring) {
    const std::size_t n = ring.size();
    if (n < 3) return;
    for (std::size_t i = 0, j = n - 1; i < n; j = i++)
      if (!(ring[j] == ring[i]))
        edges_.push_back({ring[j], ring[i], std::min(ring[j].x, ring[i].x),
                          std::max(ring[j].x, ring[i].x), std::min(ring[j].y, ring[i].y),
                          std::max(ring[j].y, ring[i].y)});
  };
  for (const ExPolygon& ex : region) {
    add_ring(ex.contour);
    for (const Polygon& h : ex.holes) add_ring(h);
  }
  if (edges_.empty()) return;
  min_x_ = max_x_ = edges_.front().p.x;
  min_y_ = max_y_ = edges_.front().p.y;
  for (const Edge& e : edges_)
    for (Vec2 v : {e.p, e.q}) {
      min_x_ = std::min(min_x_, v.x);
      max_x_ = std::max(max_x_, v.x);
      min_y_ = std::min(min_y_, v.y);
      max_y_ = std::max(max_y_, v.y);
    }
  sweep_is_x_ = max_x_ - min_x_ >= max_y_ - min_y_;
  lo_ = sweep_is_x_ ? min_x_ : min_y_;
  const double extent = (sweep_is_x_ ? max_x_ : max_y_) - lo_;
  bands_ = static_cast<std::size_t>(
      std::clamp(std::ceil(std::sqrt(static_cast<double>(edges_.size()))), 1.0, 4096.0));
  band_width_ = extent > 0.0 ? extent / static_cast<double>(bands_) : 1.0;

  // Two passes: count per band, then fill (CSR).
  band_start_.assign(bands_ + 1, 0);
  auto range = [this](const Edge& e) {
    const double s0 = sweep(e.p), s1 = sweep(e.q);
    return std::pair{band_of(std::min(s0, s1)), band_of(std::max(s0, s1))};
  };
  for (const Edge& e : edges_) {
    const auto [first, last] = range(e);
    for (std::size_t b = first; b <= last; ++b) ++band_start_[b + 1];
  }
  for (std::size_t b = 0; b < bands_; ++b) band_start_[b + 1] += band_start_[b];
  band_edges_.resize(band_start_.back());
  std::vector<std::uint32_t> fill(band_start_.begin(), band_start_.end() - 1);
  for (std::size_t i = 0; i < edges_.size(); ++i) {
    const auto [first, last] = range(edges_[i]);
    for (std::size_t b = first; b <= last; ++b)
      band_edges_[fill[b]++] = static_cast<std::uint32_t>(i);
  }
}

std::size_t PlanarRegion::band_of(double s) const {
  const double f = std::floor((s - lo_) / band_width_);
  if (!(f > 0.0)) return 0;  // also NaN
  return std::min(bands_ - 1, static_cast<std::size_t>(std::min(f, 1e9)));
}

bool PlanarRegion::contains(Vec2 p) const {
  if (edges_.empty() || p.x < min_x_ || p.x > max_x_ || p.y < min_y_ || p.y > max_y_)
    return false;
  const double sp = sweep(p), ap = across(p);
  const std::size_t b = band_of(sp);
  bool inside = false;
  for (std::uint32_t k = band_start_[b]; k < band_start_[b + 1]; ++k) {
    const Edge& e = edges_[band_edges_[k]];
    const double s0 = sweep(e.p), s1 = sweep(e.q);
    if ((s0 > sp) == (s1 > sp)) continue;
    const double a0 = across(e.p), a1 = across(e.q);
    const double a = a0 + (sp - s0) * (a1 - a0) / (s1 - s0);
    if (a > ap) inside = !inside;
  }
  return inside;
}

void PlanarRegion::crossings(Vec2 a, Vec2 b, std::vector<double>& out) const {
  if (edges_.empty()) return;
  if (std::max(a.x, b.x) < min_x_ || std::min(a.x, b.x) > max_x_ ||
      std::max(a.y, b.y) < min_y_ || std::min(a.y, b.y) > max_y_)
    return;
  const Vec2 d = b - a;
  // Edges whose box misses the segment's box (grown by a hair, for the slack below) cannot
  // meet it.
  const double grow = 1e-6 * (1.0 + std::fabs(a.x) + std::fabs(a.y) + std::fabs(d.x) + std::fabs(d.y));
  const double sx_lo = std::min(a.x, b.x) - grow, sx_hi = std::max(a.x, b.x) + grow;
  const double sy_lo = std::min(a.y, b.y) - grow, sy_hi = std::max(a.y, b.y) + grow;
  auto boxes_meet = [&](const Edge& e) {
    return e.x_hi >= sx_lo && e.x_lo <= sx_hi && e.y_hi >= sy_lo && e.y_lo <= sy_hi;
  };
  // Whether the segment meets edge e, and where (t along the segment). Both parameters get a
  // little slack: through a ring vertex, or with a segment end on an edge, rounding can put
  // the hit a hair outside both neighbouring edges or both segments, and a missed crossing
  // would leave a whole interval with a wrong value; a hit reported twice is merged later.
  constexpr double kSlack = 1e-9;
  auto hit = [&](const Edge& e, double& t) {
    const Vec2 f = e.q - e.p;
    const double den = cross(d, f);
    if (den == 0.0) return false;  // parallel (a collinear overlap changes nothing inside it)
    const Vec2 w = e.p - a;
    t = cross(w, f) / den;
    const double u = cross(w, d) / den;
    if (!(t >= -kSlack && t <= 1.0 + kSlack && u >= -kSlack && u <= 1.0 + kSlack)) return false;
    t = std::clamp(t, 0.0, 1.0);
    return true;
  };
  const double sa = sweep(a), sb = sweep(b);
  const std::size_t first = band_of(std::min(sa, sb)), last = band_of(std::max(sa, sb));
  if (2 * (last - first + 1) > bands_) {
    // Spans most bands: every edge once is cheaper than the bands with their repeats.
    double t = 0.0;
    for (const Edge& e : edges_)
      if (boxes_meet(e) && hit(e, t)) out.push_back(t);
    return;
  }
  for (std::size_t band = first; band <= last; ++band) {
    for (std::uint32_t k = band_start_[band]; k < band_start_[band + 1]; ++k) {
      const Edge& e = edges_[band_edges_[k]];
      double t = 0.0;
      if (!boxes_meet(e) || !hit(e, t)) continue;
      // Report in one band only: where the hit's sweep coordinate falls, within the bands
      // both the edge and the segment are listed in.
      const double se0 = sweep(e.p), se1 = sweep(e.q);
      const std::size_t lo = std::max(first, band_of(std::min(se0, se1)));
      const std::size_t hi = std::min(last, band_of(std::max(se0, se1)));
      const std::size_t home = std::clamp(band_of(sweep(a + d * t)), lo, hi);
      if (home == band) out.push_back(t);
    }
  }
}

}  // namespace vgrade::fields
