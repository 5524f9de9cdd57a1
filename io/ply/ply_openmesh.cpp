// The PLY module (io/ply_module.hpp), libvgrade_ply.so: a PLY body through OpenMesh's reader.
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <mutex>

#include "core/module_loader.hpp"
#include "io/ply_module.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (cmake/VgradeOptions.cmake vgrade_add_module)"
#endif

namespace vgrade::io::ply {

namespace {

using detail::Soup;

// PLY (ASCII and binary, many property layouts) goes through OpenMesh's reader into a face soup:
// no half-edge structure, so nothing is dropped for being non-manifold.

class SoupImporter final : public OpenMesh::IO::BaseImporter {
 public:
  Soup soup;
  std::size_t faces_seen = 0;
  std::size_t bad_references = 0;  // faces naming a vertex that does not exist

  using VH = OpenMesh::VertexHandle;
  using HH = OpenMesh::HalfedgeHandle;
  using FH = OpenMesh::FaceHandle;
  using EH = OpenMesh::EdgeHandle;

  VH add_vertex(const OpenMesh::Vec3f& p) override { return push({p[0], p[1], p[2]}); }
  VH add_vertex(const OpenMesh::Vec3d& p) override { return push({p[0], p[1], p[2]}); }
  VH add_vertex() override { return push({}); }
  void set_point(VH v, const OpenMesh::Vec3f& p) override {
    if (v.is_valid() && static_cast<std::size_t>(v.idx()) < soup.points.size())
      soup.points[static_cast<std::size_t>(v.idx())] = {p[0], p[1], p[2]};
  }

  FH add_face(const VHandles& handles) override {
    ++faces_seen;
    corners_.clear();
    for (const VH& v : handles) {
      if (!v.is_valid() || static_cast<std::size_t>(v.idx()) >= soup.points.size()) {
        ++bad_references;
        return FH();
      }
      corners_.push_back(static_cast<std::uint32_t>(v.idx()));
    }
    soup.add_polygon(corners_);
    return FH(static_cast<int>(faces_seen - 1));
  }

  // Half-edge level construction and attributes are not needed for a face soup.
  HH add_edge(VH, VH) override { return HH(); }
  FH add_face(HH) override { return FH(); }
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FH, int) override {}
  void set_halfedge(VH, HH) override {}
  void set_normal(VH, const OpenMesh::Vec3f&) override {}
  void set_normal(VH, const OpenMesh::Vec3d&) override {}
  void set_color(VH, const OpenMesh::Vec3uc&) override {}
  void set_color(VH, const OpenMesh::Vec4uc&) override {}
  void set_color(VH, const OpenMesh::Vec3f&) override {}
  void set_color(VH, const OpenMesh::Vec4f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec2f&) override {}
  void set_status(VH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HH, HH) override {}
  void set_face(HH, FH) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HH, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HH, const OpenMesh::Vec3f&) override {}
  void set_status(HH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(EH, const OpenMesh::Vec3uc&) override {}
  void set_color(EH, const OpenMesh::Vec4uc&) override {}
  void set_color(EH, const OpenMesh::Vec3f&) override {}
  void set_color(EH, const OpenMesh::Vec4f&) override {}
  void set_status(EH, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FH, const OpenMesh::Vec3f&) override {}
  void set_normal(FH, const OpenMesh::Vec3d&) override {}
  void set_color(FH, const OpenMesh::Vec3uc&) override {}
  void set_color(FH, const OpenMesh::Vec4uc&) override {}
  void set_color(FH, const OpenMesh::Vec3f&) override {}
  void set_color(FH, const OpenMesh::Vec4f&) override {}
  void set_status(FH, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}

  void reserve(unsigned int n_vertices, unsigned int, unsigned int n_faces) override {
    // The counts come from the file's header: trust them only as far as the file is long.
    soup.points.reserve(std::min<std::size_t>(n_vertices, max_elements));
    soup.triangles.reserve(std::min<std::size_t>(n_faces, max_elements));
  }
  std::size_t max_elements = 0;  ///< file size in bytes: no element takes less than a byte
  std::size_t n_vertices() const override { return soup.points.size(); }
  std::size_t n_faces() const override { return faces_seen; }
  std::size_t n_edges() const override { return 0; }

 private:
  VH push(Vec3 p) {
    soup.points.push_back(p);
    return VH(static_cast<int>(soup.points.size() - 1));
  }
  std::vector<std::uint32_t> corners_;
};

// OpenMesh's reader registry and its log streams are process-wide; library code must not
// print, so the streams are switched off once and reads are serialised.
std::mutex& openmesh_mutex() {
  static std::mutex mutex;
  static std::once_flag silenced;
  std::call_once(silenced, [] {
    ::omerr().disable();
    ::omlog().disable();
    ::omout().disable();
  });
  return mutex;
}

class Module final : public PlyModule {
 public:
  PlyBody read(const std::string& file, std::size_t max_elements) const override {
    SoupImporter importer;
    importer.max_elements = max_elements;
    PlyBody body;
    {
      std::lock_guard lock(openmesh_mutex());
      OpenMesh::IO::Options options;
      body.ok = OpenMesh::IO::IOManager().read(file, importer, options);
    }
    body.faces_seen = importer.faces_seen;
    body.bad_references = importer.bad_references;
    body.soup = std::move(importer.soup);
    return body;
  }
};

}  // namespace

}  // namespace vgrade::io::ply

VGRADE_MODULE_ENTRY_POINTS(vgrade_ply_module, vgrade::io::PlyModule, vgrade::io::ply::Module)
