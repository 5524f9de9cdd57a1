#include "io/mesh_writer.hpp"

#include <cstdint>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::io {

namespace {
void put_float(char*& out, double value) {
  const auto f = static_cast<float>(value);
  std::memcpy(out, &f, 4);
  out += 4;
}
}  // namespace

void write_binary_stl(const std::filesystem::path& path, const TriangleMesh& mesh,
                      const std::string& header) {
  if (mesh.faces.size() > std::numeric_limits<std::uint32_t>::max())
    throw InputError(path.string(), "", "too many triangles for binary STL");
  for (const auto& face : mesh.faces)
    for (std::uint32_t v : face)
      if (v >= mesh.vertices.size())
        throw InternalError("write_binary_stl: face references vertex " + std::to_string(v) +
                            " of " + std::to_string(mesh.vertices.size()));

  std::string data(84 + 50 * mesh.faces.size(), '\0');
  // A header starting with "solid" makes some readers take the file for ASCII.
  const std::string text = header.rfind("solid", 0) == 0 ? "binary STL written by vgrade" : header;
  std::memcpy(data.data(), text.data(), std::min<std::size_t>(text.size(), 80));
  const auto count = static_cast<std::uint32_t>(mesh.faces.size());
  std::memcpy(data.data() + 80, &count, 4);

  char* out = data.data() + 84;
  for (const auto& face : mesh.faces) {
    const Vec3& a = mesh.vertices[face[0]];
    const Vec3& b = mesh.vertices[face[1]];
    const Vec3& c = mesh.vertices[face[2]];
    const Vec3 n = normalized(cross(b - a, c - a));
    for (const Vec3& p : {n, a, b, c}) {
      put_float(out, p.x);
      put_float(out, p.y);
      put_float(out, p.z);
    }
    out += 2;  // attribute byte count stays 0
  }
  write_file_atomically(path, data);
}

}  // namespace vgrade::io
