#pragma once
/// \file grading_pieces.hpp
/// Private to the grader (engine/grading*.cpp): the constant pieces of one channel along one
/// path, and the steps that reshape them once fitted: lead and latency, ramps, merging.
/// Arc lengths are mm along the path from its first point.

#include <cstddef>
#include <span>
#include <vector>

#include "engine/grading.hpp"

namespace vgrade::grading {

/// A constant piece [s0, s1) of one channel along a path.
struct Piece {
  double s0 = 0.0;
  double s1 = 0.0;
  double value = 0.0;
  bool jump_end = false;  ///< ends at a located jump (not a continuous change)
};

/// Moves every change earlier by lead_mm + latency_s × (speed where the change happens).
/// `cumulative`: arc length at each path point; `speeds`: the path's per-point speeds, mm/s.
void apply_lead(const GradedChannel& ch, std::span<const double> cumulative,
                std::span<const float> speeds, std::vector<Piece>& pieces);

/// Replaces each located jump by a staircase over ramp_mm (at most half of either
/// neighbouring piece), with steps no larger than twice the tolerance, or fewer and taller
/// where `min_segment_mm` leaves no room for so many.
/// Returns false, leaving `pieces` as they were, when that would make more than `max_pieces`.
bool apply_ramp(const GradedChannel& ch, double min_segment_mm, std::size_t max_pieces,
                std::vector<Piece>& pieces);

/// Joins neighbours with equal values into one piece (the later one's end and jump_end).
void merge_equal_neighbours(std::vector<Piece>& pieces);

class Reference;

/// Joins equal neighbours, then removes pieces shorter than `min_segment_mm`, shortest first
/// (the leftmost of equal lengths), in O(n log n). A short piece's span is shared between its
/// neighbours, which keep their values, at the cut that leaves the least path more than
/// `tolerance` from `ref`, then the least worst deviation (a piece at a path's end goes to its
/// one neighbour). Unmodulated path is never written off nominal by a merge: no value changes.
/// Returns how many short pieces were removed.
std::size_t merge_short(double min_segment_mm, double tolerance, const Reference& ref,
                        std::vector<Piece>& pieces);

/// Rounds every value other than `nominal` to the nearest multiple of `quantum` (the step the
/// output can write; nothing when quantum ≤ 0), then joins equal neighbours.
void quantize_pieces(double quantum, double nominal, std::vector<Piece>& pieces);

/// Value of the piece covering arc length `s` (the last piece's beyond the end).
double piece_value(std::span<const Piece> pieces, double s);

}  // namespace vgrade::grading
