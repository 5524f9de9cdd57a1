// Loading the OpenVDB module (fields/vdb_module.hpp) on first use.
#include "fields/vdb_module.hpp"

#include <string>

#include "core/module_loader.hpp"
#include "fields/vdb_file_check.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (fields/CMakeLists.txt)"
#endif

namespace vgrade::fields {

namespace {

#ifdef VGRADE_VDB_LINKED

const VdbModule* load_module() { return vgrade_vdb_module(); }

#else

const VdbModule* load_module() {
  return static_cast<const VdbModule*>(load_vgrade_module(
      VGRADE_MODULE_SPEC(VGRADE_VDB, "OpenVDB module", "vgrade_vdb_module",
                         "distance grids and volume fields need", &vdb_module_loaded)));
}

#endif

LazyModule<VdbModule> g_module{load_module};

}  // namespace

const VdbModule& vdb_module() { return g_module.get(); }

bool vdb_module_loaded() { return g_module.loaded(); }

void check_vdb_file(const std::filesystem::path& file, const std::string& field_path) {
  vdb_module().check_vdb_file(file, field_path);
}

}  // namespace vgrade::fields
