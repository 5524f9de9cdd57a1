#include "core/mesh.hpp"

#include "core/error.hpp"
#include "core/hash.hpp"

namespace vgrade {

double signed_volume_mm3(const TriangleMesh& mesh) {
  const BBox3 box = mesh.bbox();
  const Vec3 centre = (box.min + box.max) * 0.5;
  double volume6 = 0.0;
  for (const auto& face : mesh.faces) {
    const Vec3 a = mesh.vertices[face[0]] - centre;
    const Vec3 b = mesh.vertices[face[1]] - centre;
    const Vec3 c = mesh.vertices[face[2]] - centre;
    volume6 += dot(a, cross(b, c));
  }
  return volume6 / 6.0;
}

std::uint64_t mesh_fingerprint(const TriangleMesh& mesh, std::uint64_t seed) {
  const std::uint64_t h =
      fnv1a64_bytes(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3), seed);
  return fnv1a64_bytes(mesh.faces.data(), mesh.faces.size() * sizeof(mesh.faces.front()), h);
}

void check_faces(const TriangleMesh& mesh, const std::string& source, const std::string& field) {
  for (const auto& f : mesh.faces)
    for (auto v : f)
      if (v >= mesh.vertices.size())
        throw InputError(source, field,
                         "face refers to vertex " + std::to_string(v) + " of " +
                             std::to_string(mesh.vertices.size()));
}

}  // namespace vgrade
