#include "engine/grading_pieces.hpp"

#include <algorithm>
#include <cmath>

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

void apply_ramp(const GradedChannel& ch, double min_segment_mm, std::vector<Piece>& pieces) {
  if (ch.ramp_mm <= 0.0 || pieces.size() < 2) return;
  const std::vector<Piece>& in = pieces;
  std::vector<Piece> out;
  out.reserve(in.size() * 4);
  double next_start = in.front().s0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    Piece p = in[i];
    p.s0 = next_start;
    const bool last = i + 1 == in.size();
    const double half =
        last ? 0.0 : std::min({0.5 * ch.ramp_mm, 0.5 * (p.s1 - p.s0), 0.5 * (in[i + 1].s1 - p.s1)});
    const double delta = last ? 0.0 : in[i + 1].value - p.value;
    double wanted = std::max(1.0, std::ceil(std::fabs(delta) / (2.0 * ch.tolerance)));
    // The steps − 1 intermediate pieces must each last longer than min_segment_mm, or
    // merge_short would take the ramp away again: fewer, taller steps where the controller
    // cannot do more. (Strictly longer: a step exactly min_segment_mm long can come out a
    // rounding unit short.)
    if (min_segment_mm > 0.0 && half > 0.0)
      wanted = std::min(wanted, std::floor(2.0 * half / min_segment_mm * (1.0 - 1e-9)) + 1.0);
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
  pieces.swap(out);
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

std::size_t merge_short(double min_segment_mm, std::vector<Piece>& pieces) {
  merge_equal_neighbours(pieces);
  std::size_t merged = 0;
  if (min_segment_mm <= 0.0) return merged;
  while (pieces.size() > 1) {
    std::size_t shortest = 0;
    for (std::size_t i = 1; i < pieces.size(); ++i)
      if (pieces[i].s1 - pieces[i].s0 < pieces[shortest].s1 - pieces[shortest].s0) shortest = i;
    if (pieces[shortest].s1 - pieces[shortest].s0 >= min_segment_mm) break;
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
    ++merged;
    merge_equal_neighbours(pieces);  // merging can make the new neighbours equal
  }
  return merged;
}

double piece_value(std::span<const Piece> pieces, double s) {
  const auto it = std::upper_bound(pieces.begin(), pieces.end(), s,
                                   [](double x, const Piece& p) { return x < p.s1; });
  return it == pieces.end() ? pieces.back().value : it->value;
}

}  // namespace vgrade::grading
