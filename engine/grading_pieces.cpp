#include "engine/grading_pieces.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

#include "engine/grading_accounting.hpp"

namespace vgrade::grading {

void apply_lead(const GradedChannel& ch, std::span<const double> cumulative,
                std::span<const float> speeds, std::vector<Piece>& pieces) {
  if ((ch.lead_mm <= 0.0 && ch.latency_s <= 0.0) || pieces.size() < 2) return;
  const double total = cumulative.back();
  auto speed_at = [&](double s) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), s);
    std::size_t k =
        static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - cumulative.begin() - 1));
    k = std::min<std::size_t>(k, speeds.size() >= 2 ? speeds.size() - 2 : 0);
    return static_cast<double>(speeds[k]);
  };
  for (std::size_t i = 0; i + 1 < pieces.size(); ++i) {
    const double s = pieces[i].s1;
    const double lead = ch.lead_mm + ch.latency_s * speed_at(s);
    const double b = std::clamp(s - lead, 0.0, total);
    pieces[i].s1 = b;
    pieces[i + 1].s0 = b;
  }
  std::vector<Piece> kept;
  kept.reserve(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Piece& p = pieces[i];
    // A later change can overtake an earlier one (a piece shorter than the lead): drop it.
    if (!kept.empty() && p.s1 <= kept.back().s1 && i + 1 < pieces.size()) continue;
    if (p.s1 > p.s0 || i + 1 == pieces.size()) kept.push_back(p);
  }
  if (kept.empty()) kept.push_back(pieces.back());
  kept.front().s0 = 0.0;
  for (std::size_t i = 1; i < kept.size(); ++i) kept[i].s0 = kept[i - 1].s1;
  kept.back().s1 = total;
  pieces.swap(kept);
}

namespace {

/// Half the ramp's length around the end of piece i, and its number of steps (1: none).
struct RampShape {
  double half = 0.0;
  int steps = 1;
};

RampShape ramp_shape(const GradedChannel& ch, double min_segment_mm, const std::vector<Piece>& in,
                     std::size_t i, double start) {
  if (i + 1 == in.size() || !in[i].jump_end) return {};
  const Piece& p = in[i];
  const double half =
      std::min({0.5 * ch.ramp_mm, 0.5 * (p.s1 - start), 0.5 * (in[i + 1].s1 - p.s1)});
  if (!(half > 0.0)) return {};
  const double delta = in[i + 1].value - p.value;
  double wanted = std::max(1.0, std::ceil(std::fabs(delta) / (2.0 * ch.tolerance)));
  // The steps − 1 intermediate pieces must each last longer than min_segment_mm, or
  // merge_short would take the ramp away again: fewer, taller steps where the controller
  // cannot do more. (Strictly longer: a step exactly min_segment_mm long can come out a
  // rounding unit short.)
  if (min_segment_mm > 0.0)
    wanted = std::min(wanted, std::floor(2.0 * half / min_segment_mm * (1.0 - 1e-9)) + 1.0);
  return {half, static_cast<int>(std::clamp(wanted, 1.0, 1e6))};
}

}  // namespace

bool apply_ramp(const GradedChannel& ch, double min_segment_mm, std::size_t max_pieces,
                std::vector<Piece>& pieces) {
  if (ch.ramp_mm <= 0.0 || pieces.size() < 2) return true;
  // Count first: a ramp of 1e6 steps per jump must be refused, not built.
  {
    std::size_t count = 0;
    double start = pieces.front().s0;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const RampShape r = ramp_shape(ch, min_segment_mm, pieces, i, start);
      count += r.steps >= 2 ? static_cast<std::size_t>(r.steps) : 1;
      if (count > max_pieces) return false;
      start = r.steps >= 2 ? pieces[i].s1 + r.half : pieces[i].s1;
    }
  }
  const std::vector<Piece>& in = pieces;
  std::vector<Piece> out;
  out.reserve(in.size() * 4);
  double next_start = in.front().s0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    Piece p = in[i];
    p.s0 = next_start;
    const RampShape r = ramp_shape(ch, min_segment_mm, in, i, p.s0);
    if (r.steps < 2) {
      out.push_back(p);
      next_start = p.s1;
      continue;
    }
    const double delta = in[i + 1].value - p.value;
    const double b = p.s1;
    p.s1 = b - r.half;
    out.push_back(p);
    const double step_len = 2.0 * r.half / (r.steps - 1);
    for (int k = 1; k < r.steps; ++k) {
      Piece q;
      q.s0 = b - r.half + (k - 1) * step_len;
      q.s1 = b - r.half + k * step_len;
      q.value = p.value + delta * k / r.steps;
      out.push_back(q);
    }
    next_start = b + r.half;
  }
  pieces.swap(out);
  return true;
}

void merge_equal_neighbours(std::vector<Piece>& pieces) {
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
}

namespace {

/// The pieces as a doubly linked list, so that removing a short piece costs O(1).
class PieceList {
 public:
  explicit PieceList(std::vector<Piece>& pieces) : pieces_(pieces) {
    const std::size_t n = pieces.size();
    prev_.resize(n);
    next_.resize(n);
    alive_.assign(n, 1);
    for (std::size_t i = 0; i < n; ++i) {
      prev_[i] = static_cast<std::ptrdiff_t>(i) - 1;
      next_[i] = i + 1 < n ? static_cast<std::ptrdiff_t>(i + 1) : -1;
    }
  }

  double length(std::size_t i) const { return pieces_[i].s1 - pieces_[i].s0; }
  bool alive(std::size_t i) const { return alive_[i] != 0; }
  std::ptrdiff_t prev(std::size_t i) const { return prev_[i]; }
  std::ptrdiff_t next(std::size_t i) const { return next_[i]; }
  const Piece& piece(std::size_t i) const { return pieces_[i]; }

  /// Removes piece p, giving [s0, cut) to its previous piece and [cut, s1) to its next
  /// (a missing neighbour gets nothing: the cut is then at that end). Values are kept.
  void split(std::size_t p, double cut) {
    const Piece sp = pieces_[p];
    const std::ptrdiff_t l = prev_[p], r = next_[p];
    if (l < 0) cut = sp.s0;
    if (r < 0) cut = sp.s1;
    if (l >= 0) {
      pieces_[l].s1 = cut;
      if (cut == sp.s1) pieces_[l].jump_end = sp.jump_end;
    }
    if (r >= 0) pieces_[r].s0 = cut;
    unlink(p);
  }

  /// Joins piece i with its next when their values are equal; returns the piece left.
  std::size_t join_equal_next(std::size_t i) {
    const std::ptrdiff_t n = next_[i];
    if (n < 0 || pieces_[n].value != pieces_[i].value) return i;
    pieces_[i].s1 = pieces_[n].s1;
    pieces_[i].jump_end = pieces_[n].jump_end;
    unlink(static_cast<std::size_t>(n));
    return i;
  }

  /// Keeps the live pieces, in order.
  void compact() {
    std::size_t n = 0;
    for (std::size_t i = 0; i < pieces_.size(); ++i)
      if (alive_[i]) pieces_[n++] = pieces_[i];
    pieces_.resize(n);
  }

 private:
  void unlink(std::size_t p) {
    const std::ptrdiff_t l = prev_[p], r = next_[p];
    if (l >= 0) next_[l] = r;
    if (r >= 0) prev_[r] = l;
    alive_[p] = 0;
  }

  std::vector<Piece>& pieces_;
  std::vector<std::ptrdiff_t> prev_, next_;
  std::vector<char> alive_;
};

/// Where to cut short piece [s0, s1] between its neighbours: [s0, cut) takes `left`, [cut, s1)
/// takes `right`. The cut leaves the least path more than `tolerance` from the reference,
/// then the least worst deviation (returned in `worst`); the earliest such cut on ties. Both
/// neighbours keep their values, so nothing changes outside the span. Candidate cuts: the
/// reference's knots in the span and the points where it crosses the neighbours' bands and
/// their midpoint.
double best_cut(const Reference& ref, double s0, double s1, double left, double right,
                double tolerance, double& worst) {
  struct Stretch {
    double a, b, ra, rb;
  };
  worst = 0.0;
  if (!(s1 > s0)) return s0;
  std::vector<Stretch> stretches;
  const auto segs = ref.segments();
  const double levels[] = {0.5 * (left + right), left - tolerance, left + tolerance,
                           right - tolerance, right + tolerance};
  std::vector<double> cuts;
  for (std::size_t k = std::min(ref.find(s0), segs.size() - 1); k < segs.size(); ++k) {
    const RefSegment& r = segs[k];
    if (r.s0 >= s1) break;
    const double a = std::max(s0, r.s0), b = std::min(s1, r.s1);
    if (!(b > a)) continue;
    const double len = r.s1 - r.s0;
    const auto at = [&](double s) {
      return len > 0.0 ? r.v0 + (r.v1 - r.v0) * std::clamp((s - r.s0) / len, 0.0, 1.0) : r.v0;
    };
    const double ra = at(a), rb = at(b);
    cuts.clear();
    if (ra != rb)
      for (double level : levels)
        if ((ra - level) * (rb - level) < 0.0) cuts.push_back(a + (b - a) * (level - ra) / (rb - ra));
    std::sort(cuts.begin(), cuts.end());
    double from = a, rfrom = ra;
    for (double c : cuts) {
      if (!(c > from && c < b)) continue;
      const double rc = at(c);
      stretches.push_back({from, c, rfrom, rc});
      from = c;
      rfrom = rc;
    }
    stretches.push_back({from, b, rfrom, rb});
  }
  const std::size_t n = stretches.size();
  if (n == 0) return s0;
  const auto out_of = [&](const Stretch& st, double v) {
    return (st.b - st.a) - length_within(st.ra - v, st.rb - v, st.b - st.a, tolerance);
  };
  const auto dev_of = [&](const Stretch& st, double v) {
    return std::max(std::fabs(st.ra - v), std::fabs(st.rb - v));
  };
  // suffix_*[k]: over stretches k..n−1 valued `right`.
  std::vector<double> suffix_out(n + 1, 0.0), suffix_dev(n + 1, 0.0);
  for (std::size_t k = n; k-- > 0;) {
    suffix_out[k] = suffix_out[k + 1] + out_of(stretches[k], right);
    suffix_dev[k] = std::max(suffix_dev[k + 1], dev_of(stretches[k], right));
  }
  double prefix_out = 0.0, prefix_dev = 0.0;
  double best_out = suffix_out[0], best_dev = suffix_dev[0], cut = s0;
  constexpr double kSameLength = 1e-9;
  for (std::size_t k = 0; k < n; ++k) {
    prefix_out += out_of(stretches[k], left);
    prefix_dev = std::max(prefix_dev, dev_of(stretches[k], left));
    const double out = prefix_out + suffix_out[k + 1];
    const double dev = std::max(prefix_dev, suffix_dev[k + 1]);
    if (out < best_out - kSameLength || (out <= best_out + kSameLength && dev < best_dev)) {
      best_out = out;
      best_dev = dev;
      cut = k + 1 == n ? s1 : stretches[k].b;
    }
  }
  worst = best_dev;
  return cut;
}

}  // namespace

std::size_t merge_short(double min_segment_mm, double tolerance, const Reference& ref,
                        std::vector<Piece>& pieces) {
  merge_equal_neighbours(pieces);
  if (min_segment_mm <= 0.0 || pieces.size() < 2) return 0;
  PieceList list(pieces);
  // Shortest first, the leftmost of equal lengths; entries are stale once their piece changed.
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  const auto consider = [&](std::size_t i) {
    if (list.length(i) < min_segment_mm) queue.push({list.length(i), i});
  };
  for (std::size_t i = 0; i < pieces.size(); ++i) consider(i);
  // A piece whose length changed is joined with equal neighbours and requeued.
  const auto settle = [&](std::ptrdiff_t at) {
    if (at < 0 || !list.alive(static_cast<std::size_t>(at))) return;
    auto i = static_cast<std::size_t>(at);
    const std::ptrdiff_t before = list.prev(i);
    if (before >= 0 && list.piece(static_cast<std::size_t>(before)).value == list.piece(i).value)
      i = list.join_equal_next(static_cast<std::size_t>(before));
    i = list.join_equal_next(i);
    consider(i);
  };
  std::size_t merged = 0;
  while (!queue.empty()) {
    const auto [len, p] = queue.top();
    queue.pop();
    if (!list.alive(p) || list.length(p) != len) continue;
    const std::ptrdiff_t l = list.prev(p), r = list.next(p);
    if (l < 0 && r < 0) break;
    const Piece& sp = list.piece(p);
    double worst = 0.0;
    const double cut =
        l >= 0 && r >= 0
            ? best_cut(ref, sp.s0, sp.s1, list.piece(static_cast<std::size_t>(l)).value,
                       list.piece(static_cast<std::size_t>(r)).value, tolerance, worst)
            : 0.0;  // split() puts a lone neighbour's cut at the far end
    list.split(p, cut);
    ++merged;
    settle(l);
    settle(r);
  }
  list.compact();
  return merged;
}

void quantize_pieces(double quantum, double nominal, std::vector<Piece>& pieces) {
  if (!(quantum > 0.0)) return;
  for (Piece& p : pieces)
    if (p.value != nominal) p.value = std::nearbyint(p.value / quantum) * quantum;
  merge_equal_neighbours(pieces);
}

double piece_value(std::span<const Piece> pieces, double s) {
  const auto it = std::upper_bound(pieces.begin(), pieces.end(), s,
                                   [](double x, const Piece& p) { return x < p.s1; });
  return it == pieces.end() ? pieces.back().value : it->value;
}

}  // namespace vgrade::grading
