#include "fields/sdf_grid.hpp"

#include <algorithm>
#include <array>
#include <cstdint>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include "core/error.hpp"
#include "core/hash.hpp"
#include "core/parallel.hpp"
#include "fields/sdf_grid_impl.hpp"

// The distance grid is split by phase: sdf_grid_build.cpp (build_sdf), sdf_grid_distance.cpp
// (the Accessor's queries), sdf_grid_file.cpp (grid files between runs).

namespace vgrade::fields {

void ensure_openvdb_initialized() {
  static const bool done = [] {
    openvdb::initialize();
    return true;
  }();
  (void)done;
}

std::shared_ptr<SdfGrid::Impl> make_impl(openvdb::FloatGrid::Ptr grid, const std::string& name,
                                         double h, double exterior_mm, double interior_mm,
                                         openvdb::Int32Grid::Ptr nearest,
                                         const TriangleMesh* mesh) {
  auto impl = std::make_shared<SdfGrid::Impl>();
  impl->grid = std::move(grid);
  impl->name = name;
  impl->voxel_mm = h;
  impl->exterior_band_mm = exterior_mm;
  impl->interior_band_mm = interior_mm;
  impl->active_voxels = impl->grid->activeVoxelCount();
  impl->memory_bytes = impl->grid->memUsage();
  if (nearest && mesh) {  // the mesh's faces are checked (check_faces)
    impl->nearest = std::move(nearest);
    impl->triangles.reserve(mesh->faces.size());
    const double s = 1.0 / h;
    for (const auto& f : mesh->faces) {
      std::array<openvdb::Vec3d, 3> t;
      for (int k = 0; k < 3; ++k) {
        const Vec3 v = mesh->vertices[f[static_cast<std::size_t>(k)]];
        t[static_cast<std::size_t>(k)] = openvdb::Vec3d(v.x * s, v.y * s, v.z * s);
      }
      impl->triangles.push_back(t);
    }
    // Per vertex its triangles (3 entries per triangle in all, whatever the valences).
    impl->corners = mesh->faces;
    impl->mesh_fingerprint = mesh_fingerprint(*mesh, kFnv1a64Offset);
    auto& start = impl->vertex_start;
    start.assign(mesh->vertices.size() + 1, 0);
    for (const auto& f : mesh->faces)
      for (auto v : f) ++start[v + 1];
    for (std::size_t v = 0; v < mesh->vertices.size(); ++v) start[v + 1] += start[v];
    impl->vertex_triangles.resize(3 * mesh->faces.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < mesh->faces.size(); ++t)
      for (auto v : mesh->faces[t]) impl->vertex_triangles[fill[v]++] = static_cast<std::uint32_t>(t);
    impl->memory_bytes += impl->nearest->memUsage() +
                          impl->triangles.size() * (sizeof(impl->triangles.front()) +
                                                    sizeof(impl->corners.front()) + 12) +
                          impl->vertex_start.size() * 4;
  }
  const openvdb::CoordBBox ab = impl->grid->evalActiveVoxelBoundingBox();
  if (!ab.empty()) {
    impl->active_bbox.extend({ab.min().x() * h, ab.min().y() * h, ab.min().z() * h});
    impl->active_bbox.extend({ab.max().x() * h, ab.max().y() * h, ab.max().z() * h});
  }
  return impl;
}

MeshTopologyReport analyze_topology(const TriangleMesh& mesh) {
  MeshTopologyReport r;
  r.triangles = mesh.faces.size();
  // One entry per directed edge: undirected key and direction bit; sorting groups an edge's uses.
  std::vector<std::uint64_t> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
      ++r.degenerate_faces;
      continue;
    }
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    if (length(cross(b - a, c - a)) == 0.0) ++r.degenerate_faces;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t u = f[e], v = f[(e + 1) % 3];
      const std::uint64_t lo = std::min(u, v), hi = std::max(u, v);
      edges.push_back((lo << 33) | (hi << 1) | (u < v ? 1u : 0u));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    std::size_t forward = 0;
    while (j < edges.size() && (edges[j] >> 1) == (edges[i] >> 1)) forward += edges[j++] & 1u;
    const std::size_t uses = j - i;
    if (uses == 1) ++r.boundary_edges;
    else if (uses > 2) ++r.non_manifold_edges;
    else if (forward != 1) ++r.inconsistent_edges;
    i = j;
  }
  return r;
}

double surface_area_mm2(const TriangleMesh& mesh) {
  double a = 0.0;
  for (const auto& f : mesh.faces) {
    const Vec3 p = mesh.vertices[f[0]], q = mesh.vertices[f[1]], s = mesh.vertices[f[2]];
    a += 0.5 * length(cross(q - p, s - p));
  }
  return a;
}

// ---------------------------------------------------------------------------------------------

SdfGrid::SdfGrid(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

const SdfGrid::Impl& SdfGrid::impl() const {
  if (!impl_) throw InternalError("SdfGrid: empty handle");
  return *impl_;
}
const std::string& SdfGrid::name() const { return impl().name; }
double SdfGrid::voxel_mm() const { return impl().voxel_mm; }
double SdfGrid::exterior_band_mm() const { return impl().exterior_band_mm; }
double SdfGrid::interior_band_mm() const { return impl().interior_band_mm; }
BBox3 SdfGrid::active_bbox() const { return impl().active_bbox; }
std::uint64_t SdfGrid::active_voxels() const { return impl().active_voxels; }
std::uint64_t SdfGrid::memory_bytes() const { return impl().memory_bytes; }

double SdfGrid::sample(Vec3 p) const {
  Accessor a(*this);
  return a.sample(p);
}

void SdfGrid::sample(std::span<const Vec3> pts, std::span<double> out) const {
  if (out.size() != pts.size()) throw InternalError("SdfGrid::sample: size mismatch");
  for_each_range(pts.size(), [&](std::size_t b, std::size_t e) {
    Accessor a(*this);
    a.sample(pts.subspan(b, e - b), out.subspan(b, e - b));
  }, auto_policy(pts.size(), 4096), 4096);
}

bool SdfGrid::has_nearest_triangles() const { return impl().nearest != nullptr; }

double SdfGrid::sample_uncached(Vec3 p) const {
  const Impl& im = impl();
  openvdb::FloatGrid::ConstAccessor acc = im.grid->getConstAccessor();
  const openvdb::Vec3d ijk = im.grid->transform().worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  return openvdb::tools::BoxSampler::sample(acc, ijk);
}

std::string openvdb_version() { return openvdb::getLibraryVersionString(); }

}  // namespace vgrade::fields
