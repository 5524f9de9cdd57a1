// The CGAL module's entry points (repair/repair_module.hpp).
#include "repair/repair_module.hpp"

#include "core/module_loader.hpp"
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

VGRADE_MODULE_ENTRY_POINTS(vgrade_cgal_module, vgrade::repair::RepairModule,
                           vgrade::repair::cgal::Module)
