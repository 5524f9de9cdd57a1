#pragma once
/// \file mesh.hpp
/// An indexed triangle mesh in millimetres, the exchange type between io/, engine/ and fields/.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.hpp"

namespace vgrade {

/// Indexed triangle soup. Faces index into `vertices`; winding is counter-clockwise seen from
/// outside for a consistently oriented closed mesh. Coordinates are millimetres.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> faces;

  bool empty() const { return faces.empty(); }
  BBox3 bbox() const {
    BBox3 box;
    for (const Vec3& v : vertices) box.extend(v);
    return box;
  }
};

/// Signed volume (divergence theorem about the bounding box's centre, which loses less to
/// cancellation far from the origin), mm³; negative when the faces wind inwards.
double signed_volume_mm3(const TriangleMesh& mesh);

/// A content hash of the vertices and faces (FNV-1a from `seed`): equal meshes, equal bytes.
std::uint64_t mesh_fingerprint(const TriangleMesh& mesh, std::uint64_t seed);

/// Throws InputError(source, field, ...) when a face refers to a vertex that does not exist.
void check_faces(const TriangleMesh& mesh, const std::string& source, const std::string& field);

}  // namespace vgrade
