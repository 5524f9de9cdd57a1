#pragma once
/// \file repair_module.hpp
/// Internal to vgrade::repair: the boundary between repair/ and the CGAL module.
///
/// The repair and the self-intersection search (repair/cgal/) are built as their own library,
/// libvgrade_cgal.so, which alone links CGAL's GMP and MPFR and runs CGAL's start-up check of
/// the rounding mode. repair_mesh and find_self_intersections load it with dlopen on first use
/// (core/module_loader.hpp), so a process that repairs nothing never maps it: it was about
/// 1 MiB and 3 000 load-time relocations of every vgrade process, and its rounding check made
/// every vgrade command abort under valgrind (docs/performance.md). A static build
/// (BUILD_SHARED_LIBS=OFF) links it into vgrade_repair instead and loads nothing.

#include "repair/mesh_repair.hpp"

namespace vgrade::repair {

/// The module's functions (repair/mesh_repair.hpp repair_mesh and find_self_intersections,
/// same errors).
class RepairModule {
 public:
  virtual ~RepairModule() = default;
  virtual TriangleMesh repair(const TriangleMesh& mesh, const RepairOptions& options,
                              RepairReport* report) const = 0;
  virtual SelfIntersections self_intersections(const TriangleMesh& mesh) const = 0;
};

/// True when this process has loaded the module (never loads it).
bool repair_module_loaded();

}  // namespace vgrade::repair

/// The module's entry points (C linkage, looked up with dlsym).
extern "C" {
/// The vgrade version the module was built for (VGRADE_VERSION).
__attribute__((visibility("default"))) const char* vgrade_cgal_module_version();
__attribute__((visibility("default"))) const vgrade::repair::RepairModule* vgrade_cgal_module();
}
