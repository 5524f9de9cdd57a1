#pragma once
/// \file mesh_writer.hpp
/// Writes triangle meshes (binary STL), e.g. placed parts exported for inspection.

#include <filesystem>
#include <string>

#include "core/mesh.hpp"

namespace vgrade::io {

/// Writes `mesh` as a little-endian binary STL (coordinates in mm, as 32-bit floats; facet
/// normals from the right-hand rule, zero for degenerate faces) through vgrade::AtomicFile.
/// `header` (at most 80 bytes kept) must not start with "solid"; a neutral one is used if it does.
/// Throws InputError naming `path` when it cannot be written.
void write_binary_stl(const std::filesystem::path& path, const TriangleMesh& mesh,
                      const std::string& header = "binary STL written by vgrade");

}  // namespace vgrade::io
