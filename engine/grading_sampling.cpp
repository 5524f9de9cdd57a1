#include "engine/grading_sampling.hpp"

#include <algorithm>
#include <cmath>

namespace vgrade::grading {

PieceFitter::PieceFitter(const GradeOptions& options, const ChannelSchema& schema,
                         ChannelSampler& sampler, std::size_t& samples)
    : options_(options), schema_(schema), sampler_(sampler), samples_(samples) {
  for (std::size_t c = 0; c < options.channels.size(); ++c)
    known_.push_back(sampler.known_jumps(c));
}

void PieceFitter::fit(std::size_t c, const PathGeometry& geometry, ChannelWork& w,
                      double& max_deviation) {
  collect_jumps(c, geometry);
  if (known_[c] == KnownJumps::ExactAndConstant) {
    pieces_between_jumps(c, geometry, w);
    return;
  }
  if (!have_base_) build_base_samples(geometry);
  have_base_ = true;
  sample_channel(c, geometry, w);
  add_jump_samples(c, geometry, w);
  refine_channel(c, geometry, w);
  fit_pieces(c, geometry.total_length(), w, max_deviation);
}

void PieceFitter::build_base_samples(const PathGeometry& geometry) {
  base_s_.clear();
  base_points_.clear();
  const auto cum = geometry.cumulative();
  const double step = std::max(options_.sample_step_mm, 1e-6);
  base_s_.push_back(0.0);
  for (std::size_t k = 0; k + 1 < cum.size(); ++k) {
    const double len = cum[k + 1] - cum[k];
    const auto m = static_cast<std::size_t>(std::max(1.0, std::ceil(len / step)));
    for (std::size_t j = 1; j <= m; ++j)
      base_s_.push_back(j == m ? cum[k + 1] : cum[k] + len * static_cast<double>(j) / m);
  }
  base_points_.reserve(base_s_.size());
  for (double s : base_s_) base_points_.push_back(geometry.machine_at(s));
}

void PieceFitter::sample_channel(std::size_t c, const PathGeometry&, ChannelWork& w) {
  values_.assign(base_s_.size(), 0.0);
  sampler_.sample(c, base_points_, layer_, values_);
  samples_ += base_s_.size();
  w.samples.resize(base_s_.size());
  for (std::size_t i = 0; i < base_s_.size(); ++i) w.samples[i] = {base_s_[i], values_[i]};
}

/// The sampler's exact jumps of channel c along the path: sorted arc lengths strictly inside.
void PieceFitter::collect_jumps(std::size_t c, const PathGeometry& geometry) {
  jumps_.clear();
  if (known_[c] == KnownJumps::None) return;
  const auto cum = geometry.cumulative();
  for (std::size_t k = 0; k + 1 < cum.size(); ++k) {
    const double len = cum[k + 1] - cum[k];
    if (!(len > 0.0)) continue;
    jump_t_.clear();
    sampler_.jumps(c, geometry.machine_vertex(k), geometry.machine_vertex(k + 1), layer_, jump_t_);
    for (double t : jump_t_) jumps_.push_back(cum[k] + std::clamp(t, 0.0, 1.0) * len);
  }
  std::sort(jumps_.begin(), jumps_.end());
  // A crossing through a ring vertex comes once per edge; a path through a vertex of its own
  // at a crossing comes once per segment. Keep one, and none at the path's ends.
  constexpr double kSame = 1e-7;
  const double total = geometry.total_length();
  std::size_t n = 0;
  for (double s : jumps_) {
    if (s <= kSame || s >= total - kSame) continue;
    if (n > 0 && s - jumps_[n - 1] <= kSame) continue;
    jumps_[n++] = s;
  }
  jumps_.resize(n);
}

/// A channel constant between its jumps: one piece per interval, valued at its middle.
void PieceFitter::pieces_between_jumps(std::size_t c, const PathGeometry& geometry,
                                       ChannelWork& w) {
  const double total = geometry.total_length();
  w.pieces.clear();
  jump_points_.clear();
  for (std::size_t i = 0; i <= jumps_.size(); ++i) {
    const double s0 = i > 0 ? jumps_[i - 1] : 0.0, s1 = i < jumps_.size() ? jumps_[i] : total;
    w.pieces.push_back({s0, s1, 0.0, i < jumps_.size()});
    jump_points_.push_back(geometry.machine_at(0.5 * (s0 + s1)));
  }
  jump_values_.assign(jump_points_.size(), 0.0);
  sampler_.sample(c, jump_points_, layer_, jump_values_);
  samples_ += jump_points_.size();
  for (std::size_t i = 0; i < w.pieces.size(); ++i) w.pieces[i].value = jump_values_[i];
}

/// Samples on both sides of every exact jump, half of locate_tolerance_mm apart (clear of the
/// bisection's stop at locate_tolerance_mm, which would otherwise split the pair off-centre
/// when rounding makes the gap a hair wider), merged into the channel's samples: the jump is
/// then located without bisection.
void PieceFitter::add_jump_samples(std::size_t c, const PathGeometry& geometry, ChannelWork& w) {
  if (jumps_.empty()) return;
  const double total = geometry.total_length();
  const double half = 0.25 * options_.locate_tolerance_mm;
  jump_points_.clear();
  jump_s_.clear();
  for (double s : jumps_)
    for (double q : {std::max(0.0, s - half), std::min(total, s + half)}) jump_s_.push_back(q);
  // Two jumps closer than locate_tolerance_mm interleave their pairs.
  std::sort(jump_s_.begin(), jump_s_.end());
  for (double q : jump_s_) jump_points_.push_back(geometry.machine_at(q));
  jump_values_.assign(jump_points_.size(), 0.0);
  sampler_.sample(c, jump_points_, layer_, jump_values_);
  samples_ += jump_points_.size();
  // A sample between a jump's pair would split it off-centre: drop it, so the piece
  // boundary (the pair's midpoint) is the jump itself (jumps_ is sorted).
  const auto inside_pair = [&](double q) {
    const auto it = std::lower_bound(jumps_.begin(), jumps_.end(), q);
    return (it != jumps_.end() && *it - q < half) ||
           (it != jumps_.begin() && q - *std::prev(it) < half);
  };
  refined_.clear();
  refined_.reserve(w.samples.size() + jump_s_.size());
  std::size_t i = 0, j = 0;
  while (i < w.samples.size() || j < jump_s_.size()) {
    if (j == jump_s_.size() || (i < w.samples.size() && w.samples[i].s <= jump_s_[j])) {
      if (inside_pair(w.samples[i].s) && w.samples[i].s > 0.0 && w.samples[i].s < total) {
        ++i;
        continue;
      }
      refined_.push_back(w.samples[i++]);
    } else {
      refined_.push_back({jump_s_[j], jump_values_[j]});
      ++j;
    }
  }
  w.samples.swap(refined_);
}

double PieceFitter::eval(std::size_t c, const PathGeometry& geometry, double s) {
  const Vec3 p = geometry.machine_at(s);
  double v = 0.0;
  sampler_.sample(c, std::span<const Vec3>(&p, 1), layer_, std::span<double>(&v, 1));
  ++samples_;
  return v;
}

/// Inserts samples between neighbours that differ by more than the tolerance, until they
/// agree or are closer than locate_tolerance_mm (a jump, located by bisection).
void PieceFitter::refine_channel(std::size_t c, const PathGeometry& geometry, ChannelWork& w) {
  const double tol = options_.channels[c].tolerance;
  refined_.clear();
  refined_.push_back(w.samples.front());
  for (std::size_t i = 1; i < w.samples.size(); ++i) {
    const Sample a = w.samples[i - 1], b = w.samples[i];
    if (std::fabs(b.v - a.v) > tol) refine_interval(c, geometry, a, b, tol, 0);
    refined_.push_back(b);
  }
  w.samples.swap(refined_);
}

void PieceFitter::refine_interval(std::size_t c, const PathGeometry& geometry, Sample a, Sample b,
                                  double tol, int depth) {
  if (b.s - a.s <= options_.locate_tolerance_mm || depth > 60) return;
  const double sm = 0.5 * (a.s + b.s);
  const Sample m{sm, eval(c, geometry, sm)};
  if (std::fabs(m.v - a.v) > tol) refine_interval(c, geometry, a, m, tol, depth + 1);
  refined_.push_back(m);
  if (std::fabs(b.v - m.v) > tol) refine_interval(c, geometry, m, b, tol, depth + 1);
}

/// Greedy constant pieces: each spans consecutive samples whose values fit within ±tol of
/// the piece value (the mid-range). Where the field is exactly nominal (two equal nominal
/// samples: outside every field, or where a clamped formula is flat) the piece is exactly
/// nominal and ends where the field leaves ±tol of it, and a piece crossing a change stops on
/// the sample where such a stretch begins: unmodulated path is never written a tolerance off
/// nominal because a change begins or ends next to it. Neighbouring samples differ by at most
/// tol after refinement unless they straddle a located jump; at a continuous change the boundary
/// goes where the linear interpolation of the samples leaves the piece's band, so the emitted value
/// stays within tol of the interpolated field along the whole piece.
void PieceFitter::fit_pieces(std::size_t c, double total, ChannelWork& w, double& max_deviation) {
  const double tol = options_.channels[c].tolerance;
  const double nominal = schema_.nominal[options_.channels[c].schema_index];
  w.pieces.clear();
  const auto& smp = w.samples;
  std::size_t i = 0;
  double start = 0.0;
  bool carry = false;
  double carry_value = 0.0;
  double max_dev = max_deviation;
  while (i < smp.size()) {
    double lo = smp[i].v, hi = smp[i].v;
    if (carry) {
      lo = std::min(lo, carry_value);
      hi = std::max(hi, carry_value);
    }
    const double anchor = smp[i].v;
    // A piece entered mid-interval (carry) starts at carry_value: anchor only if that is
    // within tol of the plateau too.
    const bool plateau = anchor == nominal && i + 1 < smp.size() && smp[i + 1].v == anchor &&
                         (!carry || std::fabs(carry_value - anchor) <= tol);
    std::size_t j = i + 1;
    bool ends_at_plateau = false;  // a mid-range piece stops on the sample a plateau starts at
    while (j < smp.size()) {
      const double nlo = std::min(lo, smp[j].v), nhi = std::max(hi, smp[j].v);
      if (plateau ? std::fabs(smp[j].v - anchor) > tol : nhi - nlo > 2.0 * tol) break;
      lo = nlo;
      hi = nhi;
      if (!plateau && smp[j].v == nominal && j + 1 < smp.size() && smp[j + 1].v == nominal &&
          0.5 * (lo + hi) != nominal) {
        ends_at_plateau = true;
        break;
      }
      ++j;
    }
    Piece piece;
    piece.s0 = start;
    piece.value = plateau ? anchor : 0.5 * (lo + hi);  // lo == hi gives lo exactly
    max_dev = std::max(max_dev, std::max(hi - piece.value, piece.value - lo));
    carry = false;
    if (ends_at_plateau) {
      // The field up to sample j is within the band; the plateau from j gets its own piece.
      piece.s1 = smp[j].s;
    } else if (j < smp.size()) {
      const Sample a = smp[j - 1], b = smp[j];
      const double gap = b.s - a.s;
      if (gap <= 2.0 * options_.locate_tolerance_mm || b.v == a.v) {
        piece.s1 = 0.5 * (a.s + b.s);
        piece.jump_end = true;
      } else {
        const double edge = b.v > piece.value ? piece.value + tol : piece.value - tol;
        const double t = std::clamp((edge - a.v) / (b.v - a.v), 0.0, 1.0);
        piece.s1 = a.s + t * gap;
        carry = true;
        carry_value = edge;
      }
    } else {
      piece.s1 = total;
    }
    start = piece.s1;
    w.pieces.push_back(piece);
    i = j;
  }
  max_deviation = max_dev;
}

}  // namespace vgrade::grading
