#pragma once
/// \file grade_checks.hpp
/// What the grading did, measured on the graded toolpaths, and the warnings a user must see:
/// channels out of tolerance (and why), `min_segment_mm` that cannot follow a field's gradient,
/// decimals too coarse for a tolerance, channels that stay nominal everywhere, and child parts
/// that modulate nothing (with how deep they reach and how deep they would have to).

#include <optional>
#include <string>
#include <vector>

#include "engine/grading.hpp"
#include "io/job_file.hpp"

namespace vgrade::pipeline {

struct JobResult;

/// One child part's effect on the deposition, measured on the graded toolpaths against the
/// child's exact cross-sections at the build's layers (slicing frame).
struct ChildCoverage {
  std::string part;
  std::vector<std::string> channels;  ///< the graded channels whose fields read the child
  std::size_t layers_crossed = 0;     ///< layers where the child's section meets the build's
  std::size_t layers_touched = 0;     ///< layers where path inside the child is modulated
  double inside_length_mm = 0.0;      ///< deposition path inside the child
  double modulated_length_mm = 0.0;   ///< of which a channel of the child's is off nominal
  /// The child's footprint on the build: its section inside the outermost bead's band (the
  /// build's section less its inset by one bead width), summed over layers; and the part of
  /// it that modulated beads (their centre lines swept to their width) cover.
  double footprint_mm2 = 0.0;
  double covered_mm2 = 0.0;
  /// How far the child reaches into the build part (the deepest point of its section inside
  /// the build's, from the build's outline, in-plane), measured when it modulates nothing.
  std::optional<double> reach_mm;
  double bead_centre_depth_mm = 0.0;  ///< the outermost bead's centre line, from the outline
  double covered_fraction() const { return footprint_mm2 > 0.0 ? covered_mm2 / footprint_mm2 : 0.0; }
};

/// Coverage of every child part the graded channels read, in job order.
std::vector<ChildCoverage> child_coverage(const io::Job& job, const JobResult& result);

struct PlacedPart;

/// validate's cheap form of the child check: slices the build and each child a graded channel
/// reads (no planning, no grading) and warns, as a run would, for a child that misses the build
/// part or reaches less deep than the outermost bead's centre line.
void check_children(const io::Job& job, const std::vector<PlacedPart>& parts,
                    const PlacedPart& build, std::vector<std::string>* warnings);

/// The grading warnings of a computed job (appended to `warnings`).
void grading_warnings(const io::Job& job, const JobResult& result,
                      std::vector<std::string>& warnings);

/// True when a field of `channel` reads part `part`: a region or ramp on it, or an expression
/// naming `d_<part>`.
bool channel_reads_part(const fields::ChannelSpec& channel, const std::string& part);

/// The step a channel is written in (10^−decimals of its G-code word), 0 when the dialect
/// writes it with no word.
double written_quantum(const io::Job& job, const std::string& channel);

}  // namespace vgrade::pipeline
