// The module's entry points, the grid state shared by its files, and `.vdb` level sets.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include <array>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/hash.hpp"
#include "core/module_loader.hpp"
#include "fields/vdb/vdb_grid.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (fields/CMakeLists.txt)"
#endif

namespace vgrade::fields::vdb {

std::shared_ptr<VdbSdfGrid> make_grid(openvdb::FloatGrid::Ptr grid, const std::string& name,
                                      double h, double exterior_mm, double interior_mm,
                                      openvdb::Int32Grid::Ptr nearest, const TriangleMesh* mesh) {
  auto impl = std::make_shared<VdbSdfGrid>();
  impl->grid = std::move(grid);
  impl->name = name;
  impl->voxel_mm = h;
  impl->exterior_band_mm = exterior_mm;
  impl->interior_band_mm = interior_mm;
  impl->active_voxels = impl->grid->activeVoxelCount();
  impl->memory_bytes = impl->grid->memUsage();
  if (nearest && mesh) {  // the mesh's faces are checked (check_faces)
    impl->nearest = std::move(nearest);
    impl->nearest_triangles = true;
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
      for (auto v : mesh->faces[t])
        impl->vertex_triangles[fill[v]++] = static_cast<std::uint32_t>(t);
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

double VdbSdfGrid::sample_uncached(Vec3 p) const {
  openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
  const openvdb::Vec3d ijk = grid->transform().worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  return openvdb::tools::BoxSampler::sample(acc, ijk);
}

void write_level_sets(std::span<const std::pair<std::string, const SdfGrid::Impl*>> grids,
                      const std::filesystem::path& path) {
  openvdb::GridPtrVec out;
  for (const auto& [name, impl] : grids) {
    openvdb::FloatGrid::Ptr copy = vdb_grid(*impl).grid->deepCopy();
    copy->setName(name);
    copy->setGridClass(openvdb::GRID_LEVEL_SET);
    out.push_back(copy);
  }
  // OpenVDB writes to a file name: a unique temporary next to the target, then renamed.
  AtomicPath tmp(path);
  try {
    openvdb::io::File file(tmp.path().string());
    file.write(out);
    file.close();
  } catch (const std::exception& e) {
    throw InputError(path.string(), "", std::string("cannot write the grids: ") + e.what());
  }
  tmp.commit();
}

namespace {

class Module final : public VdbModule {
 public:
  // The module is loaded on first use, and every use goes through this object: OpenVDB's
  // grid, metadata and map registries are filled before anything reads or writes a file.
  Module() { openvdb::initialize(); }

  std::shared_ptr<const SdfGrid::Impl> build_grid(const SdfGridRequest& request,
                                                  SdfBuildReport& report) const override {
    return vdb::build_grid(request, report);
  }
  void write_grid_file(const SdfGrid::Impl& grid, const SdfBuildReport& report,
                       const std::filesystem::path& path) const override {
    vdb::write_grid_file(grid, report, path);
  }
  std::shared_ptr<const SdfGrid::Impl> read_grid_file(const std::filesystem::path& path,
                                                      SdfBuildReport* report,
                                                      const TriangleMesh* mesh) const override {
    return vdb::read_grid_file(path, report, mesh);
  }
  void write_level_sets(std::span<const std::pair<std::string, const SdfGrid::Impl*>> grids,
                        const std::filesystem::path& path) const override {
    vdb::write_level_sets(grids, path);
  }
  std::shared_ptr<const VolumeGrid> read_volume(const std::filesystem::path& file,
                                                const std::string& grid,
                                                const std::string& field_path) const override {
    return vdb::read_volume(file, grid, field_path);
  }
  void check_vdb_file(const std::filesystem::path& file,
                      const std::string& field_path) const override {
    vdb::check_vdb_file(file, field_path);
  }
  std::string library_version() const override { return openvdb::getLibraryVersionString(); }
};

}  // namespace

}  // namespace vgrade::fields::vdb

VGRADE_MODULE_ENTRY_POINTS(vgrade_vdb_module, vgrade::fields::VdbModule,
                           vgrade::fields::vdb::Module)
