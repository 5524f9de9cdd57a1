// Float EXR images (io/exr_io.hpp): written and read by the OpenEXR module, loaded on first use
// (io/exr_module.hpp).
#include "io/exr_io.hpp"

#include "core/module_loader.hpp"
#include "io/exr_module.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (io/CMakeLists.txt)"
#endif

namespace vgrade::io {

namespace {

#ifdef VGRADE_EXR_LINKED

const ExrModule* load_module() { return vgrade_exr_module(); }

#else

const ExrModule* load_module() {
  return static_cast<const ExrModule*>(load_vgrade_module(
      VGRADE_MODULE_SPEC(VGRADE_EXR, "OpenEXR module", "vgrade_exr_module",
                         "reading and writing EXR files needs", &exr_module_loaded)));
}

#endif

LazyModule<ExrModule> g_module{load_module};

}  // namespace

bool exr_module_loaded() { return g_module.loaded(); }

const ExrChannel* ExrImage::find(const std::string& name) const {
  for (const ExrChannel& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

void write_exr(const std::filesystem::path& path, int width, int height,
               const std::vector<ExrChannel>& channels, const ExrAttributes& attributes) {
  g_module.get().write(path, width, height, channels, attributes);
}

ExrImage read_exr(const std::filesystem::path& path) { return g_module.get().read(path); }

}  // namespace vgrade::io
