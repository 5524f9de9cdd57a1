// The CGAL module's entry points (repair/repair_module.hpp).
#include "repair/repair_module.hpp"

#include "repair/cgal/cgal_setup.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (cmake/VgradeOptions.cmake vgrade_add_module)"
#endif

namespace vgrade::repair::cgal {

namespace {

class Module final : public RepairModule {
 public:
  TriangleMesh repair(const TriangleMesh& mesh, const RepairOptions& options,
                      RepairReport* report) const override {
    return cgal::repair_mesh(mesh, options, report);
  }
  SelfIntersections self_intersections(const TriangleMesh& mesh) const override {
    return cgal::find_self_intersections(mesh);
  }
};

}  // namespace

}  // namespace vgrade::repair::cgal

extern "C" const char* vgrade_cgal_module_version() { return VGRADE_VERSION; }

extern "C" const vgrade::repair::RepairModule* vgrade_cgal_module() {
  static const vgrade::repair::cgal::Module module;
  return &module;
}
