// libFuzzer target: io::read_mesh on arbitrary bytes, written to a temp file whose extension
// (VGRADE_FUZZ_MESH_EXT: ".stl", ".obj", ".ply" or ".off") picks the reader. read_mesh has no
// in-memory entry point, so each input goes through a file in /dev/shm (or $TMPDIR).
// Contract checked: read_mesh returns a mesh whose faces index existing vertices and whose
// coordinates are finite, or throws vgrade::InputError. Anything else is a finding.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/error.hpp"
#include "io/mesh_reader.hpp"

#ifndef VGRADE_FUZZ_MESH_EXT
#error "define VGRADE_FUZZ_MESH_EXT"
#endif

namespace {

std::filesystem::path scratch_file() {
  const char* tmp = std::getenv("TMPDIR");
  std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : (tmp ? tmp : "/tmp");
  return dir / ("vgrade_fuzz_" + std::to_string(::getpid()) + VGRADE_FUZZ_MESH_EXT);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path path = scratch_file();
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
  }
  try {
    vgrade::io::MeshReadReport report;
    const vgrade::TriangleMesh mesh = vgrade::io::read_mesh(path, &report);
    for (const vgrade::Vec3& v : mesh.vertices)
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) std::abort();
    for (const auto& face : mesh.faces)
      for (const auto index : face)
        if (index >= mesh.vertices.size()) std::abort();
    if (mesh.faces.empty()) std::abort();  // documented: no triangles is an InputError
  } catch (const vgrade::InputError&) {
    // The expected outcome for malformed input.
  }
  return 0;
}
