#pragma once
/// \file grading_accounting.hpp
/// Private to the grader (engine/grading*.cpp): the field a channel should follow along one
/// path (its reference), and how far a set of constant pieces is from it.
///
/// The reference is what the grader knows of the field: for a sampled channel, the linear
/// interpolation of its samples (taken every sample_step_mm, at most half a voxel, refined
/// where neighbours differ by more than the tolerance), with a step at the middle of any
/// interval the fitter treats as a located jump; for a channel constant between exact jumps,
/// those constant intervals. Deviations are measured exactly against this piecewise-linear
/// function (no sampling of the difference).

#include <cstddef>
#include <span>
#include <vector>

#include "engine/grading_pieces.hpp"

namespace vgrade::grading {

struct Sample;

/// A stretch [s0, s1) of the reference on which it is linear from v0 to v1.
struct RefSegment {
  double s0 = 0.0, s1 = 0.0;
  double v0 = 0.0, v1 = 0.0;
  bool linear() const { return v0 != v1; }
};

/// The reference of one channel along one path, sorted by arc length, covering [0, total].
class Reference {
 public:
  /// From samples: linear between neighbours, a step at the middle of any gap of at most
  /// `jump_gap_mm` (a located jump).
  void from_samples(std::span<const Sample> samples, double total, double jump_gap_mm);
  /// From constant pieces (a channel constant between exact jumps).
  void from_pieces(std::span<const Piece> pieces);

  std::span<const RefSegment> segments() const { return segments_; }
  /// Index of the first segment that ends after `s`.
  std::size_t find(double s) const;

 private:
  std::vector<RefSegment> segments_;
};

/// How far constant pieces are from a reference, measured exactly.
struct Deviation {
  double length_mm = 0.0;          ///< path length measured
  double within_mm = 0.0;          ///< within the tolerance
  double within_2x_mm = 0.0;       ///< within twice the tolerance
  double max = 0.0;                ///< worst |piece − reference|
  double max_s = 0.0;              ///< arc length of the worst point
  double out_mm() const { return length_mm - within_mm; }
};

/// Deviation of `pieces` (covering the path) from `ref` against `tolerance`. A point counts as
/// within when |piece − reference| ≤ tolerance + slack, the slack covering the single-precision
/// storage of written values (relative 1e-7).
Deviation measure_deviation(const Reference& ref, std::span<const Piece> pieces,
                            double tolerance);

/// Length of the part of [0, len] on which |d0 + (d1 − d0)·s/len| ≤ bound (a linear
/// difference over a stretch of length len).
double length_within(double d0, double d1, double len, double bound);

/// Steepest |dv/ds| of the reference (units per mm), and where it is: over its linear
/// stretches and, when `window_mm` > 0, over consecutive windows of that length whose change
/// is not mostly one step (a sampled field steeper than the bisection resolves shows as many
/// small steps; a jump, as one step, is not a gradient). Pass the sampling step.
double steepest_gradient(const Reference& ref, double window_mm = 0.0, double* at_s = nullptr);

}  // namespace vgrade::grading
