#pragma once
/// \file mesh.hpp
/// An indexed triangle mesh in millimetres, the exchange type between io/, engine/ and fields/.

#include <array>
#include <cstdint>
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

}  // namespace vgrade
