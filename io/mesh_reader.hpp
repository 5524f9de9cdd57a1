#pragma once
/// \file mesh_reader.hpp
/// Reads triangle meshes (binary and ASCII STL, OBJ, PLY, OFF) in millimetres.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace vgrade::io {

/// What happened while reading: format found and anything repaired or dropped.
struct MeshReadReport {
  std::string format;                  ///< "stl-binary", "stl-ascii", "obj", "ply", "off"
  std::size_t input_triangles = 0;     ///< triangles in the file (after fan-triangulating polygons)
  std::size_t merged_vertices = 0;     ///< duplicate vertex positions welded (STL)
  std::vector<std::string> warnings;   ///< user-facing, each names what and how many
};

/// Reads `path`; the format comes from the extension (and the STL header for binary vs ASCII).
/// Vertices with identical coordinates are welded so faces share indices (topology).
/// Throws InputError naming the file for: missing or empty file, unknown format, truncated
/// binary STL (triangle count does not match size), NaN/Inf coordinates, no triangles.
/// Also for malformed text (the field names the line), truncated ASCII STL/OFF/PLY and faces
/// that index a missing vertex. Faces with a repeated corner are kept (io::analyze_mesh counts
/// them as degenerate); faces with fewer than 3 corners are dropped with a warning.
TriangleMesh read_mesh(const std::filesystem::path& path, MeshReadReport* report = nullptr);

}  // namespace vgrade::io
