#pragma once
/// \file toolpath.hpp
/// The toolpath model: per layer, flat arrays of points and per-segment values, so millions
/// of segments cost no per-segment heap allocation.
///
/// Segment k of a path runs from point `first + k` to `first + k + 1`; its width, speed and
/// channel values are stored at the index of its start point. A closed path repeats its first
/// point at the end, so it has `count - 1` explicit segments like an open one. The slot of a
/// path's last point carries no segment (its values are copies and are ignored).
///
/// Coordinates are millimetres in the slicing frame; `Toolpaths::to_machine` maps
/// (x, y, layer z) to machine coordinates (identity for the default +Z direction).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.hpp"
#include "core/transform.hpp"

namespace vgrade {

enum class PathKind : std::uint8_t { OuterPerimeter, Inset, Skin, Infill, Skeleton, Travel };

/// Stable lower-case name ("outer_perimeter", "inset", "skin", "infill", "skeleton", "travel").
std::string_view to_string(PathKind kind);

/// Named per-segment parameter channels shared by a whole job (e.g. `esp`, `power_w`), each
/// with its nominal value. Index order is the declaration order.
struct ChannelSchema {
  std::vector<std::string> names;
  std::vector<double> nominal;

  std::size_t size() const { return names.size(); }
  /// Index of `name`, or -1 when absent.
  int index_of(std::string_view name) const;
  /// Adds a channel (or updates the nominal of an existing one); returns its index.
  int add(std::string name, double nominal_value);
};

/// One path within a layer.
struct Path {
  PathKind kind = PathKind::Infill;
  bool closed = false;
  std::uint32_t first = 0;  ///< index of the first point in LayerToolpaths::points
  std::uint32_t count = 0;  ///< number of points (segments = count - 1)
  std::uint32_t region = 0; ///< settings region id (0 = the build's own settings)

  std::uint32_t segment_count() const { return count > 0 ? count - 1 : 0; }
};

/// All paths of one layer, in print order.
struct LayerToolpaths {
  int index = 0;             ///< layer number from 0
  double z_mm = 0.0;         ///< deposition height (top of the layer) in the slicing frame
  double height_mm = 0.0;    ///< layer thickness
  std::size_t channel_count = 0;

  std::vector<Vec2> points;
  std::vector<float> width_mm;      ///< per point: bead width of the segment starting there
  std::vector<float> speed_mm_s;    ///< per point: feed speed of the segment starting there
  std::vector<float> channel_values;///< per point, `channel_count` values interleaved
  std::vector<Path> paths;

  /// Appends a path. Closed paths get their first point repeated at the end. Every segment gets
  /// `width`, `speed` and `channels` (size must equal channel_count). Paths with fewer than two
  /// distinct points are dropped. Returns the path index or -1 if dropped.
  int add_path(PathKind kind, bool closed, std::span<const Vec2> pts, float width, float speed,
               std::span<const float> channels, std::uint32_t region = 0);

  float channel(std::size_t point, std::size_t c) const {
    return channel_values[point * channel_count + c];
  }
  std::size_t segment_count() const;
  /// Sum of deposition segment lengths (all kinds except Travel), mm.
  double deposition_length_mm() const;
};

/// A whole job's toolpaths.
struct Toolpaths {
  ChannelSchema channels;
  Affine3 to_machine;  ///< slicing frame → machine frame
  std::vector<LayerToolpaths> layers;

  std::size_t segment_count() const;
  double deposition_length_mm() const;
};

}  // namespace vgrade
