#pragma once
/// \file grading_sampling.hpp
/// Private to the grader (engine/grading*.cpp): one path's arc-length geometry, and the fitting
/// of one channel's field along it by constant pieces (sampling, exact jumps, bisection, the
/// greedy fit). See engine/grading.hpp for the method.

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

#include "engine/grading.hpp"
#include "engine/grading_pieces.hpp"

namespace vgrade::grading {

struct Sample {
  double s = 0.0;  ///< arc length, mm
  double v = 0.0;  ///< field value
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

/// One channel's samples and fitted pieces along the current path.
struct ChannelWork {
  std::vector<Sample> samples;
  std::vector<Piece> pieces;
};

/// Fits graded channels along paths by constant pieces. One per task (it owns scratch buffers
/// and calls the task's sampler).
class PieceFitter {
 public:
  /// Every sample taken is counted into `samples`.
  PieceFitter(const GradeOptions& options, const ChannelSchema& schema, ChannelSampler& sampler,
              std::size_t& samples);

  /// Starts a path of layer `layer` (the sampling points along it are made on first need).
  void begin_path(int layer) {
    layer_ = layer;
    have_base_ = false;
  }
  /// Fits graded channel `c` along the current path into `w.pieces`; raises `max_deviation`
  /// to the largest |piece value − sample| seen.
  void fit(std::size_t c, const PathGeometry& geometry, ChannelWork& w, double& max_deviation);
  /// What the sampler knows of channel c's jumps.
  KnownJumps known(std::size_t c) const { return known_[c]; }

 private:
  void build_base_samples(const PathGeometry& geometry);
  void sample_channel(std::size_t c, const PathGeometry& geometry, ChannelWork& w);
  void collect_jumps(std::size_t c, const PathGeometry& geometry);
  void pieces_between_jumps(std::size_t c, const PathGeometry& geometry, ChannelWork& w);
  void add_jump_samples(std::size_t c, const PathGeometry& geometry, ChannelWork& w);
  double eval(std::size_t c, const PathGeometry& geometry, double s);
  void refine_channel(std::size_t c, const PathGeometry& geometry, ChannelWork& w);
  void refine_interval(std::size_t c, const PathGeometry& geometry, Sample a, Sample b, double tol,
                       int depth);
  void fit_pieces(std::size_t c, double total, ChannelWork& w, double& max_deviation);

  const GradeOptions& options_;
  const ChannelSchema& schema_;
  ChannelSampler& sampler_;
  std::size_t& samples_;
  int layer_ = 0;
  bool have_base_ = false;
  std::vector<KnownJumps> known_;  ///< per channel, from the sampler
  std::vector<double> base_s_;
  std::vector<Vec3> base_points_;
  std::vector<double> values_;
  std::vector<Sample> refined_;
  std::vector<double> jumps_, jump_t_, jump_s_, jump_values_;
  std::vector<Vec3> jump_points_;
};

}  // namespace vgrade::grading
