// The module's grid reader: trilinear reads, and exact distances to the nearest triangles.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include <openvdb/openvdb.h>
#include <openvdb/math/Proximity.h>

#include "fields/vdb/vdb_grid.hpp"

namespace vgrade::fields::vdb {

namespace {

class VdbReader final : public SdfReader {
 public:
  explicit VdbReader(const VdbSdfGrid& im)
      : reader(im.grid->tree()), inv_voxel(1.0 / im.voxel_mm), voxel(im.voxel_mm), impl(&im) {
    if (im.nearest) nearest.emplace(im.nearest->tree());
  }

  double sample(Vec3 p) override {
    return reader.sample(p.x * inv_voxel, p.y * inv_voxel, p.z * inv_voxel);
  }
  void sample(std::span<const Vec3> pts, std::span<double> out) override;
  double distance(Vec3 p) override;
  void distance(std::span<const Vec3> pts, std::span<double> out) override;

  CachedTrilinear reader;
  double inv_voxel;
  double voxel;
  const VdbSdfGrid* impl;
  std::optional<openvdb::Int32Grid::ConstAccessor> nearest;
};

void VdbReader::sample(std::span<const Vec3> pts, std::span<double> out) {
  const double s = inv_voxel;
  const std::size_t n = std::min(pts.size(), out.size());
  for (std::size_t i = 0; i < n; ++i)
    out[i] = reader.sample(pts[i].x * s, pts[i].y * s, pts[i].z * s);
}

double VdbReader::distance(Vec3 p) {
  VdbReader& st = *this;
  const double s = st.inv_voxel;
  const openvdb::Vec3d q(p.x * s, p.y * s, p.z * s);
  const double phi = st.reader.sample(q[0], q[1], q[2]);
  if (!st.nearest) return phi;
  const VdbSdfGrid& im = *st.impl;
  // The nearest triangles of the 8 voxel centres around q: usually q's own nearest is one of
  // them or around one of them (the walk below). The result is never below the true distance,
  // and at most the distance to a corner's nearest triangle, d(corner) + |q − corner|.
  const openvdb::Coord c0 = openvdb::Coord::floor(q);
  std::array<openvdb::Int32, 8> ids{};
  const auto count = static_cast<openvdb::Int32>(im.triangles.size());
  for (int k = 0; k < 8; ++k) {
    const openvdb::Coord c = c0.offsetBy(k >> 2, (k >> 1) & 1, k & 1);
    openvdb::Int32& id = ids[static_cast<std::size_t>(k)];
    if (!st.nearest->probeValue(c, id) || id < 0 || id >= count) return phi;
  }
  // The best triangle so far (ties to the lower index), the barycentric coordinates of q's
  // nearest point on it, and the triangles measured already (a fan shares most of its
  // triangles with the candidates and with the fan walked before it; measuring one twice
  // cannot change the best).
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t best_id = 0;
  openvdb::Vec3d best_uvw(1.0, 0.0, 0.0);
  std::array<std::uint32_t, 64> seen{};
  std::size_t n_seen = 0;
  const auto consider = [&](std::uint32_t id) {
    const auto seen_end = seen.begin() + static_cast<std::ptrdiff_t>(n_seen);
    if (std::find(seen.begin(), seen_end, id) != seen_end) return;
    if (n_seen < seen.size()) seen[n_seen++] = id;
    const auto& t = im.triangles[id];
    openvdb::Vec3d uvw;
    const openvdb::Vec3d cp = openvdb::math::closestPointOnTriangleToPoint(t[0], t[1], t[2], q, uvw);
    const double d2 = (cp - q).lengthSqr();
    if (d2 < best || (d2 == best && id < best_id)) {
      best = d2;
      best_id = id;
      best_uvw = uvw;
    }
  };
  const auto on_corner = [](double w) { return w > 1e-9; };
  for (const openvdb::Int32 id : ids) consider(static_cast<std::uint32_t>(id));  // once each
  if (!std::isfinite(best)) return phi;  // degenerate candidates only
  // While q's nearest point on the best triangle is on its boundary, walk to a nearer triangle
  // around that edge's two corners, or that corner's (the voxel centres' nearest triangles can
  // miss q's own by a few triangles on a fine mesh).
  for (int step = 0; step < 16; ++step) {
    const openvdb::Vec3d at = best_uvw;
    if (on_corner(at[0]) && on_corner(at[1]) && on_corner(at[2])) break;  // inside the triangle
    const std::uint32_t from = best_id;
    for (int k = 0; k < 3; ++k) {
      if (!on_corner(at[k])) continue;  // not a corner of the feature q's nearest point is on
      const std::uint32_t v = im.corners[from][static_cast<std::size_t>(k)];
      for (std::uint32_t j = im.vertex_start[v]; j < im.vertex_start[v + 1]; ++j)
        consider(im.vertex_triangles[j]);
    }
    if (best_id == from) break;
  }
  const double d = std::sqrt(best) * st.voxel;
  return phi < 0.0 ? -std::min(d, im.interior_band_mm) : std::min(d, im.exterior_band_mm);
}

void VdbReader::distance(std::span<const Vec3> pts, std::span<double> out) {
  const std::size_t n = std::min(pts.size(), out.size());
  if (!nearest) return sample(pts.first(n), out.first(n));
  for (std::size_t i = 0; i < n; ++i) out[i] = distance(pts[i]);
}

}  // namespace

std::unique_ptr<SdfReader> VdbSdfGrid::reader() const { return std::make_unique<VdbReader>(*this); }

}  // namespace vgrade::fields::vdb
