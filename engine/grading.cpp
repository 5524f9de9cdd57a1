#include "engine/grading.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace vgrade {

namespace {

struct Sample {
  double s = 0.0;
  double v = 0.0;
};

/// A constant piece [s0, s1) of one channel along a path.
struct Piece {
  double s0 = 0.0;
  double s1 = 0.0;
  double value = 0.0;
  bool jump_end = false;  ///< ends at a located jump (not a continuous change)
};

/// Arc-length parametrisation of one path in machine coordinates.
class PathGeometry {
 public:
  PathGeometry(const LayerToolpaths& layer, const Path& path, const Affine3& to_machine)
      : points_(layer.points.data() + path.first, path.count),
        to_machine_(to_machine),
        z_(layer.z_mm - 0.5 * layer.height_mm) {
    cumulative_.resize(points_.size());
    cumulative_[0] = 0.0;
    for (std::size_t i = 1; i < points_.size(); ++i)
      cumulative_[i] = cumulative_[i - 1] + length(points_[i] - points_[i - 1]);
  }

  double total_length() const { return cumulative_.back(); }
  std::span<const double> cumulative() const { return cumulative_; }

  /// Planar position at arc length s (slicing frame).
  Vec2 planar_at(double s) const {
    const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
    std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(
        0, std::min<std::ptrdiff_t>(it - cumulative_.begin() - 1,
                                    static_cast<std::ptrdiff_t>(points_.size()) - 2)));
    const double len = cumulative_[k + 1] - cumulative_[k];
    const double t = len > 0.0 ? std::clamp((s - cumulative_[k]) / len, 0.0, 1.0) : 0.0;
    return points_[k] + (points_[k + 1] - points_[k]) * t;
  }

  Vec3 machine_at(double s) const {
    const Vec2 p = planar_at(s);
    return to_machine_.apply({p.x, p.y, z_});
  }
  /// Vertex k in machine coordinates.
  Vec3 machine_vertex(std::size_t k) const {
    return to_machine_.apply({points_[k].x, points_[k].y, z_});
  }

 private:
  std::span<const Vec2> points_;
  const Affine3& to_machine_;
  double z_;
  std::vector<double> cumulative_;
};

struct ChannelWork {
  std::vector<Sample> samples;
  std::vector<Piece> pieces;
};

/// Per-layer accumulators, reduced in layer order at the end.
struct LayerStats {
  std::size_t segments_in = 0;
  std::size_t segments_out = 0;
  std::size_t samples = 0;
  std::vector<ChannelGradeStats> channels;
  /// per channel: the shortest piece bounded by a continuous change (for the uniform baseline)
  std::vector<double> shortest_continuous;
  std::vector<double> path_lengths;  ///< of graded paths, for the uniform baseline
};

class PathGrader {
 public:
  PathGrader(const GradeOptions& options, const ChannelSchema& schema, ChannelSampler& sampler,
             LayerStats& stats)
      : options_(options), schema_(schema), sampler_(sampler), stats_(stats) {
    work_.resize(options.channels.size());
    for (std::size_t c = 0; c < options.channels.size(); ++c)
      known_.push_back(sampler.known_jumps(c));
  }

  void grade(const LayerToolpaths& in, const Path& path, const Affine3& to_machine,
             LayerToolpaths& out) {
    const PathGeometry geometry(in, path, to_machine);
    const double total = geometry.total_length();
    layer_ = in.index;
    stats_.segments_in += path.segment_count();
    stats_.path_lengths.push_back(total);

    bool have_base = false;
    for (std::size_t c = 0; c < options_.channels.size(); ++c) {
      ChannelWork& w = work_[c];
      collect_jumps(c, geometry);
      if (known_[c] == KnownJumps::ExactAndConstant) {
        pieces_between_jumps(c, geometry, w);
      } else {
        if (!have_base) build_base_samples(geometry);
        have_base = true;
        sample_channel(c, geometry, w);
        add_jump_samples(c, geometry, w);
        refine_channel(c, geometry, w);
        fit_pieces(c, total, w);
      }
      apply_lead(options_.channels[c], in, path, geometry, w);
      apply_ramp(c, w);
      merge_short(c, w);
      record_stats(c, w);
    }
    emit(in, path, geometry, out);
  }

 private:
  void build_base_samples(const PathGeometry& geometry) {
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

  void sample_channel(std::size_t c, const PathGeometry&, ChannelWork& w) {
    values_.assign(base_s_.size(), 0.0);
    sampler_.sample(c, base_points_, layer_, values_);
    stats_.samples += base_s_.size();
    w.samples.resize(base_s_.size());
    for (std::size_t i = 0; i < base_s_.size(); ++i) w.samples[i] = {base_s_[i], values_[i]};
  }

  /// The sampler's exact jumps of channel c along the path: sorted arc lengths strictly inside.
  void collect_jumps(std::size_t c, const PathGeometry& geometry) {
    jumps_.clear();
    if (known_[c] == KnownJumps::None) return;
    const auto cum = geometry.cumulative();
    for (std::size_t k = 0; k + 1 < cum.size(); ++k) {
      const double len = cum[k + 1] - cum[k];
      if (!(len > 0.0)) continue;
      jump_t_.clear();
      sampler_.jumps(c, geometry.machine_vertex(k), geometry.machine_vertex(k + 1), layer_,
                     jump_t_);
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
  void pieces_between_jumps(std::size_t c, const PathGeometry& geometry, ChannelWork& w) {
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
    stats_.samples += jump_points_.size();
    for (std::size_t i = 0; i < w.pieces.size(); ++i) w.pieces[i].value = jump_values_[i];
  }

  /// Samples on both sides of every exact jump, half of locate_tolerance_mm apart (clear of the
  /// bisection's stop at locate_tolerance_mm, which would otherwise split the pair off-centre
  /// when rounding makes the gap a hair wider), merged into the channel's samples: the jump is
  /// then located without bisection.
  void add_jump_samples(std::size_t c, const PathGeometry& geometry, ChannelWork& w) {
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
    stats_.samples += jump_points_.size();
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

  double eval(std::size_t c, const PathGeometry& geometry, double s) {
    const Vec3 p = geometry.machine_at(s);
    double v = 0.0;
    sampler_.sample(c, std::span<const Vec3>(&p, 1), layer_, std::span<double>(&v, 1));
    ++stats_.samples;
    return v;
  }

  /// Inserts samples between neighbours that differ by more than the tolerance, until they
  /// agree or are closer than locate_tolerance_mm (a jump, located by bisection).
  void refine_channel(std::size_t c, const PathGeometry& geometry, ChannelWork& w) {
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

  void refine_interval(std::size_t c, const PathGeometry& geometry, Sample a, Sample b,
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
  /// tol after refinement unless they straddle a located jump; at a continuous change the boundary goes
  /// where the linear interpolation of the samples leaves the piece's band, so the emitted
  /// value stays within tol of the interpolated field along the whole piece.
  void fit_pieces(std::size_t c, double total, ChannelWork& w) {
    const double tol = options_.channels[c].tolerance;
    const double nominal = schema_.nominal[options_.channels[c].schema_index];
    w.pieces.clear();
    const auto& smp = w.samples;
    std::size_t i = 0;
    double start = 0.0;
    bool carry = false;
    double carry_value = 0.0;
    double max_dev = stats_.channels[c].max_deviation;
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
    stats_.channels[c].max_deviation = max_dev;
  }

  /// Moves every change earlier by lead_mm + latency_s × (speed where the change happens).
  static void apply_lead(const GradedChannel& ch, const LayerToolpaths& in, const Path& path,
                         const PathGeometry& geometry, ChannelWork& w) {
    if ((ch.lead_mm <= 0.0 && ch.latency_s <= 0.0) || w.pieces.size() < 2) return;
    const double total = geometry.total_length();
    const auto cum = geometry.cumulative();
    auto speed_at = [&](double s) {
      const auto it = std::upper_bound(cum.begin(), cum.end(), s);
      std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - cum.begin() - 1));
      k = std::min<std::size_t>(k, path.count >= 2 ? path.count - 2 : 0);
      return static_cast<double>(in.speed_mm_s[path.first + k]);
    };
    for (std::size_t i = 0; i + 1 < w.pieces.size(); ++i) {
      const double s = w.pieces[i].s1;
      const double lead = ch.lead_mm + ch.latency_s * speed_at(s);
      const double b = std::clamp(s - lead, 0.0, total);
      w.pieces[i].s1 = b;
      w.pieces[i + 1].s0 = b;
    }
    std::vector<Piece> kept;
    kept.reserve(w.pieces.size());
    for (std::size_t i = 0; i < w.pieces.size(); ++i) {
      const Piece& p = w.pieces[i];
      // A later change can overtake an earlier one (a piece shorter than the lead): drop it.
      if (!kept.empty() && p.s1 <= kept.back().s1 && i + 1 < w.pieces.size()) continue;
      if (p.s1 > p.s0 || i + 1 == w.pieces.size()) kept.push_back(p);
    }
    if (kept.empty()) kept.push_back(w.pieces.back());
    kept.front().s0 = 0.0;
    for (std::size_t i = 1; i < kept.size(); ++i) kept[i].s0 = kept[i - 1].s1;
    kept.back().s1 = total;
    w.pieces.swap(kept);
  }

  /// Replaces each located jump by a staircase over ramp_mm (at most half of either
  /// neighbouring piece), with steps no larger than twice the tolerance, or fewer and taller
  /// where min_segment_mm leaves no room for so many.
  void apply_ramp(std::size_t c, ChannelWork& w) {
    const GradedChannel& ch = options_.channels[c];
    if (ch.ramp_mm <= 0.0 || w.pieces.size() < 2) return;
    const std::vector<Piece>& in = w.pieces;
    std::vector<Piece> out;
    out.reserve(in.size() * 4);
    double next_start = in.front().s0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      Piece p = in[i];
      p.s0 = next_start;
      const bool last = i + 1 == in.size();
      const double half =
          last ? 0.0
               : std::min({0.5 * ch.ramp_mm, 0.5 * (p.s1 - p.s0), 0.5 * (in[i + 1].s1 - p.s1)});
      const double delta = last ? 0.0 : in[i + 1].value - p.value;
      double wanted = std::max(1.0, std::ceil(std::fabs(delta) / (2.0 * ch.tolerance)));
      // The steps − 1 intermediate pieces must each last longer than min_segment_mm, or
      // merge_short would take the ramp away again: fewer, taller steps where the controller
      // cannot do more. (Strictly longer: a step exactly min_segment_mm long can come out a
      // rounding unit short.)
      if (options_.min_segment_mm > 0.0 && half > 0.0)
        wanted = std::min(
            wanted, std::floor(2.0 * half / options_.min_segment_mm * (1.0 - 1e-9)) + 1.0);
      const int steps = static_cast<int>(std::clamp(wanted, 1.0, 1e6));
      if (last || !p.jump_end || half <= 0.0 || steps < 2) {
        out.push_back(p);
        next_start = p.s1;
        continue;
      }
      const double b = p.s1;
      p.s1 = b - half;
      out.push_back(p);
      const double step_len = 2.0 * half / (steps - 1);
      for (int k = 1; k < steps; ++k) {
        Piece r;
        r.s0 = b - half + (k - 1) * step_len;
        r.s1 = b - half + k * step_len;
        r.value = p.value + delta * k / steps;
        out.push_back(r);
      }
      next_start = b + half;
    }
    w.pieces.swap(out);
  }

  void merge_short(std::size_t c, ChannelWork& w) {
    auto& pieces = w.pieces;
    // Neighbours with equal values are one piece.
    std::size_t n = 0;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (n > 0 && pieces[n - 1].value == pieces[i].value) {
        pieces[n - 1].s1 = pieces[i].s1;
        pieces[n - 1].jump_end = pieces[i].jump_end;
      } else {
        pieces[n++] = pieces[i];
      }
    }
    pieces.resize(n);
    const double min_len = options_.min_segment_mm;
    if (min_len <= 0.0) return;
    while (pieces.size() > 1) {
      std::size_t shortest = 0;
      for (std::size_t i = 1; i < pieces.size(); ++i)
        if (pieces[i].s1 - pieces[i].s0 < pieces[shortest].s1 - pieces[shortest].s0)
          shortest = i;
      if (pieces[shortest].s1 - pieces[shortest].s0 >= min_len) break;
      const double v = pieces[shortest].value;
      std::size_t into;
      if (shortest == 0) {
        into = 1;
      } else if (shortest + 1 == pieces.size()) {
        into = shortest - 1;
      } else {
        const double dp = std::fabs(pieces[shortest - 1].value - v);
        const double dn = std::fabs(pieces[shortest + 1].value - v);
        into = dn < dp ? shortest + 1 : shortest - 1;
      }
      Piece& target = pieces[into];
      target.s0 = std::min(target.s0, pieces[shortest].s0);
      target.s1 = std::max(target.s1, pieces[shortest].s1);
      if (into < shortest) target.jump_end = pieces[shortest].jump_end;
      pieces.erase(pieces.begin() + static_cast<std::ptrdiff_t>(shortest));
      ++stats_.channels[c].merged_short;
      // Merging can make the new neighbours equal.
      for (std::size_t i = 1; i < pieces.size();) {
        if (pieces[i - 1].value == pieces[i].value) {
          pieces[i - 1].s1 = pieces[i].s1;
          pieces[i - 1].jump_end = pieces[i].jump_end;
          pieces.erase(pieces.begin() + static_cast<std::ptrdiff_t>(i));
        } else {
          ++i;
        }
      }
    }
  }

  void record_stats(std::size_t c, const ChannelWork& w) {
    ChannelGradeStats& st = stats_.channels[c];
    const double nominal = schema_.nominal[options_.channels[c].schema_index];
    for (std::size_t i = 0; i < w.pieces.size(); ++i) {
      const Piece& p = w.pieces[i];
      st.min_value = std::min(st.min_value, p.value);
      st.max_value = std::max(st.max_value, p.value);
      if (std::fabs(p.value - nominal) > 1e-12) st.modulated_length_mm += p.s1 - p.s0;
      const bool continuous_start = i > 0 && !w.pieces[i - 1].jump_end;
      const bool continuous_end = i + 1 < w.pieces.size() && !p.jump_end;
      if ((continuous_start || continuous_end) && p.s1 > p.s0)
        stats_.shortest_continuous[c] = std::min(stats_.shortest_continuous[c], p.s1 - p.s0);
    }
    st.pieces += w.pieces.size();
  }

  double piece_value(std::size_t c, double s) const {
    const auto& pieces = work_[c].pieces;
    const auto it = std::upper_bound(pieces.begin(), pieces.end(), s,
                                     [](double x, const Piece& p) { return x < p.s1; });
    return it == pieces.end() ? pieces.back().value : it->value;
  }

  void emit(const LayerToolpaths& in, const Path& path, const PathGeometry& geometry,
            LayerToolpaths& out) {
    // Union of all channels' breakpoints, strictly inside the path.
    breaks_.clear();
    const double total = geometry.total_length();
    for (const ChannelWork& w : work_)
      for (std::size_t i = 0; i + 1 < w.pieces.size(); ++i) breaks_.push_back(w.pieces[i].s1);
    std::sort(breaks_.begin(), breaks_.end());
    constexpr double kEps = 1e-6;
    std::vector<double> kept;
    kept.reserve(breaks_.size());
    for (double b : breaks_) {
      if (b <= kEps || b >= total - kEps) continue;
      if (!kept.empty() && b - kept.back() < std::max(kEps, options_.min_segment_mm)) continue;
      kept.push_back(b);
    }

    const auto cum = geometry.cumulative();
    const std::size_t cc = in.channel_count;
    Path np = path;
    np.first = static_cast<std::uint32_t>(out.points.size());
    std::size_t next_break = 0;
    double prev_s = 0.0;
    auto push_point = [&](Vec2 p, std::size_t src_seg) {
      // Values for the segment that STARTS at this point; filled when the next point arrives.
      out.points.push_back(p);
      out.width_mm.push_back(in.width_mm[path.first + src_seg]);
      out.speed_mm_s.push_back(in.speed_mm_s[path.first + src_seg]);
      for (std::size_t k = 0; k < cc; ++k)
        out.channel_values.push_back(in.channel_values[(path.first + src_seg) * cc + k]);
    };
    auto set_segment_values = [&](double s_mid) {
      // The segment starting at the previously pushed point.
      const std::size_t idx = out.points.size() - 1;
      for (std::size_t c = 0; c < options_.channels.size(); ++c)
        out.channel_values[idx * cc + options_.channels[c].schema_index] =
            static_cast<float>(piece_value(c, s_mid));
    };
    const std::size_t last = path.count - 1;
    push_point(in.points[path.first], 0);
    for (std::size_t k = 0; k < last; ++k) {
      const double seg_end = cum[k + 1];
      while (next_break < kept.size() && kept[next_break] < seg_end - kEps) {
        const double b = kept[next_break++];
        if (b <= cum[k] + kEps) continue;
        set_segment_values(0.5 * (prev_s + b));
        push_point(geometry.planar_at(b), k);
        prev_s = b;
      }
      set_segment_values(0.5 * (prev_s + seg_end));
      push_point(in.points[path.first + k + 1], std::min(k + 1, last - 1));
      prev_s = seg_end;
    }
    np.count = static_cast<std::uint32_t>(out.points.size() - np.first);
    stats_.segments_out += np.segment_count();
    out.paths.push_back(np);
  }

  const GradeOptions& options_;
  const ChannelSchema& schema_;
  ChannelSampler& sampler_;
  LayerStats& stats_;
  int layer_ = 0;
  std::vector<ChannelWork> work_;
  std::vector<KnownJumps> known_;  ///< per channel, from the sampler
  std::vector<double> base_s_;
  std::vector<Vec3> base_points_;
  std::vector<double> values_;
  std::vector<Sample> refined_;
  std::vector<double> breaks_;
  std::vector<double> jumps_, jump_t_, jump_s_, jump_values_;
  std::vector<Vec3> jump_points_;
};

void copy_path(const LayerToolpaths& in, const Path& path, LayerToolpaths& out) {
  Path np = path;
  np.first = static_cast<std::uint32_t>(out.points.size());
  const std::size_t cc = in.channel_count;
  out.points.insert(out.points.end(), in.points.begin() + path.first,
                    in.points.begin() + path.first + path.count);
  out.width_mm.insert(out.width_mm.end(), in.width_mm.begin() + path.first,
                      in.width_mm.begin() + path.first + path.count);
  out.speed_mm_s.insert(out.speed_mm_s.end(), in.speed_mm_s.begin() + path.first,
                        in.speed_mm_s.begin() + path.first + path.count);
  out.channel_values.insert(out.channel_values.end(),
                            in.channel_values.begin() + path.first * cc,
                            in.channel_values.begin() + (path.first + path.count) * cc);
  out.paths.push_back(np);
}

}  // namespace

Toolpaths grade_toolpaths(const Toolpaths& paths, const GradeOptions& options,
                          const ChannelSamplerFactory& make_sampler, GradeReport* report,
                          const ProgressFn& progress) {
  for (const GradedChannel& c : options.channels) {
    if (c.schema_index >= paths.channels.size())
      throw InternalError("grade_toolpaths: channel index outside the schema");
    if (!(c.tolerance > 0.0)) throw InternalError("grade_toolpaths: tolerance must be > 0");
  }
  Toolpaths out;
  out.channels = paths.channels;
  out.to_machine = paths.to_machine;
  out.layers.resize(paths.layers.size());
  std::vector<LayerStats> stats(paths.layers.size());
  const std::size_t nc = options.channels.size();
  std::atomic<std::size_t> done{0};
  std::atomic<bool> cancelled{false};

  for_each_range(
      paths.layers.size(),
      [&](std::size_t begin, std::size_t end) {
        std::unique_ptr<ChannelSampler> sampler = nc > 0 ? make_sampler() : nullptr;
        for (std::size_t li = begin; li < end; ++li) {
          const LayerToolpaths& in = paths.layers[li];
          LayerToolpaths& lo = out.layers[li];
          LayerStats& st = stats[li];
          st.channels.assign(nc, ChannelGradeStats{});
          for (auto& ch : st.channels) {
            ch.min_value = std::numeric_limits<double>::infinity();
            ch.max_value = -std::numeric_limits<double>::infinity();
          }
          st.shortest_continuous.assign(nc, std::numeric_limits<double>::infinity());
          lo.index = in.index;
          lo.z_mm = in.z_mm;
          lo.height_mm = in.height_mm;
          lo.channel_count = in.channel_count;
          if (cancelled.load(std::memory_order_relaxed) || nc == 0) {
            lo = in;
            continue;
          }
          PathGrader grader(options, paths.channels, *sampler, st);
          for (const Path& p : in.paths) {
            if ((p.kind == PathKind::Travel && !options.grade_travel) || p.count < 2) {
              copy_path(in, p, lo);
              st.segments_in += p.segment_count();
              st.segments_out += p.segment_count();
            } else {
              grader.grade(in, p, paths.to_machine, lo);
            }
          }
          const std::size_t n = ++done;
          if (!report_progress(progress, "grading",
                               static_cast<double>(n) / paths.layers.size()))
            cancelled = true;
        }
      },
      ExecutionPolicy::Par, 1);
  // A cancelled grade has no result: half-graded layers must not reach a writer.
  if (cancelled) throw Cancelled("grading");

  if (report) {
    GradeReport r;
    r.channels.assign(nc, ChannelGradeStats{});
    std::vector<double> shortest(nc, std::numeric_limits<double>::infinity());
    for (std::size_t c = 0; c < nc; ++c) {
      r.channels[c].min_value = std::numeric_limits<double>::infinity();
      r.channels[c].max_value = -std::numeric_limits<double>::infinity();
    }
    for (const LayerStats& st : stats) {
      r.segments_in += st.segments_in;
      r.segments_out += st.segments_out;
      r.samples += st.samples;
      for (std::size_t c = 0; c < nc && c < st.channels.size(); ++c) {
        const ChannelGradeStats& s = st.channels[c];
        ChannelGradeStats& t = r.channels[c];
        t.min_value = std::min(t.min_value, s.min_value);
        t.max_value = std::max(t.max_value, s.max_value);
        t.pieces += s.pieces;
        t.merged_short += s.merged_short;
        t.max_deviation = std::max(t.max_deviation, s.max_deviation);
        t.modulated_length_mm += s.modulated_length_mm;
        shortest[c] = std::min(shortest[c], st.shortest_continuous[c]);
      }
    }
    for (std::size_t c = 0; c < nc; ++c) {
      ChannelGradeStats& t = r.channels[c];
      if (!std::isfinite(t.min_value)) t.min_value = t.max_value = 0.0;
      // Uniform baseline: every graded path cut at the shortest continuous piece length.
      for (const LayerStats& st : stats)
        for (double len : st.path_lengths)
          t.uniform_pieces += std::isfinite(shortest[c]) && shortest[c] > 0.0
                                  ? static_cast<std::size_t>(std::ceil(len / shortest[c]))
                                  : 1;
    }
    *report = std::move(r);
  }
  return out;
}

}  // namespace vgrade
