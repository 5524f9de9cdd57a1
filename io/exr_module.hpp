#pragma once
/// \file exr_module.hpp
/// Internal to vgrade::io: the boundary between io/ and the OpenEXR module.
///
/// The EXR writer and reader (io/exr/) are built as their own library, libvgrade_exr.so, which
/// alone links OpenEXR, Iex and Imath. write_exr and read_exr load it with dlopen on first use
/// (core/module_loader.hpp), so a process that writes no EXR file (every `slice` and `run`)
/// never maps those libraries: about 1.1 MiB of every vgrade process (docs/performance.md). A
/// static build (BUILD_SHARED_LIBS=OFF) links it into vgrade_io instead and loads nothing.

#include <filesystem>
#include <vector>

#include "io/exr_io.hpp"

namespace vgrade::io {

/// The module's functions (io/exr_io.hpp write_exr and read_exr, same errors).
class ExrModule {
 public:
  virtual ~ExrModule() = default;
  virtual void write(const std::filesystem::path& path, int width, int height,
                     const std::vector<ExrChannel>& channels,
                     const ExrAttributes& attributes) const = 0;
  virtual ExrImage read(const std::filesystem::path& path) const = 0;
};

/// True when this process has loaded the module (never loads it).
bool exr_module_loaded();

}  // namespace vgrade::io

/// The module's entry points (C linkage, looked up with dlsym).
extern "C" {
/// The vgrade version the module was built for (VGRADE_VERSION).
__attribute__((visibility("default"))) const char* vgrade_exr_module_version();
__attribute__((visibility("default"))) const vgrade::io::ExrModule* vgrade_exr_module();
}
