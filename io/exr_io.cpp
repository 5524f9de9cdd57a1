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

#ifndef VGRADE_EXR_MODULE_FILE
#error "VGRADE_EXR_MODULE_FILE and VGRADE_EXR_INSTALL_LIBDIR: see io/CMakeLists.txt"
#endif

const ExrModule* load_module() {
  ModuleSpec spec;
  spec.title = "OpenEXR module";
  spec.file = VGRADE_EXR_MODULE_FILE;
  spec.install_libdir = VGRADE_EXR_INSTALL_LIBDIR;
  spec.entry = "vgrade_exr_module";
  spec.version = VGRADE_VERSION;
  spec.purpose = "reading and writing EXR files needs";
  spec.anchor = reinterpret_cast<const void*>(&exr_module_loaded);
  return static_cast<const ExrModule*>(load_vgrade_module(spec));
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
