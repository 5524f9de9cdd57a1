#pragma once
/// \file ply_module.hpp
/// Internal to vgrade::io: the boundary between io/ and the PLY module.
///
/// OpenMesh's PLY reader (io/ply/) is built as its own library, libvgrade_ply.so, which alone
/// links OpenMesh. io/mesh_reader_ply.cpp checks a PLY file's header itself and loads the module
/// with dlopen for the body on first use (core/module_loader.hpp), so a process that reads no
/// PLY file never maps OpenMesh, whose start-up registers its property types: about 1.1 MiB of
/// every vgrade process (docs/performance.md). A static build (BUILD_SHARED_LIBS=OFF) links it
/// into vgrade_io instead and loads nothing.

#include <cstddef>
#include <string>

#include "io/mesh_reader_impl.hpp"

namespace vgrade::io {

/// What OpenMesh's reader made of a PLY file's body.
struct PlyBody {
  bool ok = false;                 ///< OpenMesh read the file
  detail::Soup soup;
  std::size_t faces_seen = 0;      ///< faces the body listed, kept or not
  std::size_t bad_references = 0;  ///< faces naming a vertex that does not exist
};

/// The module's function: reads `file` (already checked: its header, and that the body can
/// hold what the header announces), reserving at most `max_elements` points and faces.
class PlyModule {
 public:
  virtual ~PlyModule() = default;
  virtual PlyBody read(const std::string& file, std::size_t max_elements) const = 0;
};

/// True when this process has loaded the module (never loads it).
bool ply_module_loaded();

}  // namespace vgrade::io

/// The module's entry points (C linkage, looked up with dlsym).
extern "C" {
/// The vgrade version the module was built for (VGRADE_VERSION).
__attribute__((visibility("default"))) const char* vgrade_ply_module_version();
__attribute__((visibility("default"))) const vgrade::io::PlyModule* vgrade_ply_module();
}
