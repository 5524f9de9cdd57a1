#include "engine/toolpath.hpp"

#include "core/error.hpp"

namespace vgrade {

std::string_view to_string(PathKind kind) {
  switch (kind) {
    case PathKind::OuterPerimeter: return "outer_perimeter";
    case PathKind::Inset: return "inset";
    case PathKind::Skin: return "skin";
    case PathKind::Infill: return "infill";
    case PathKind::Skeleton: return "skeleton";
    case PathKind::Travel: return "travel";
  }
  return "unknown";
}

int ChannelSchema::index_of(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

int ChannelSchema::add(std::string name, double nominal_value) {
  const int existing = index_of(name);
  if (existing >= 0) {
    nominal[static_cast<std::size_t>(existing)] = nominal_value;
    return existing;
  }
  names.push_back(std::move(name));
  nominal.push_back(nominal_value);
  return static_cast<int>(names.size() - 1);
}

int LayerToolpaths::add_path(PathKind kind, bool closed, std::span<const Vec2> pts, float width,
                             float speed, std::span<const float> channels,
                             std::uint32_t region) {
  if (channels.size() != channel_count)
    throw InternalError("LayerToolpaths::add_path: channel count mismatch");
  const std::size_t start = points.size();
  for (const Vec2& p : pts)
    if (points.size() == start || !(points.back() == p)) points.push_back(p);
  if (closed && points.size() - start >= 2 && points.back() == points[start]) points.pop_back();
  const std::size_t distinct = points.size() - start;
  if (distinct < 2 || (closed && distinct < 3)) {
    points.resize(start);
    return -1;
  }
  if (closed) points.push_back(points[start]);
  const std::size_t n = points.size() - start;
  width_mm.resize(points.size(), width);
  speed_mm_s.resize(points.size(), speed);
  channel_values.reserve(points.size() * channel_count);
  for (std::size_t i = 0; i < n; ++i)
    channel_values.insert(channel_values.end(), channels.begin(), channels.end());
  Path path;
  path.kind = kind;
  path.closed = closed;
  path.first = static_cast<std::uint32_t>(start);
  path.count = static_cast<std::uint32_t>(n);
  path.region = region;
  paths.push_back(path);
  return static_cast<int>(paths.size() - 1);
}

std::size_t LayerToolpaths::segment_count() const {
  std::size_t n = 0;
  for (const Path& p : paths) n += p.segment_count();
  return n;
}

double LayerToolpaths::deposition_length_mm() const {
  double total = 0.0;
  for_each_segment(*this, deposition_paths, [&](const Segment& s) { total += s.length_mm(); });
  return total;
}

double path_length_mm(const LayerToolpaths& layer, const Path& path) {
  double total = 0.0;
  for (const Segment& s : segments(layer, path)) total += s.length_mm();
  return total;
}

std::size_t Toolpaths::segment_count() const {
  std::size_t n = 0;
  for (const LayerToolpaths& l : layers) n += l.segment_count();
  return n;
}

double Toolpaths::deposition_length_mm() const {
  double total = 0.0;
  for (const LayerToolpaths& l : layers) total += l.deposition_length_mm();
  return total;
}

}  // namespace vgrade
