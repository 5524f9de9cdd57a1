#pragma once
/// \file cgal_setup.hpp
/// Internal to the CGAL module (repair/cgal/): CGAL's failure handling as this library needs it.
///
/// The library is built with CGAL_DEBUG, so CGAL checks its assertions and preconditions
/// even in release builds and throws CGAL::Failure_exception where it would otherwise run on
/// into undefined behaviour (CGAL 5.5's experimental autorefinement crashed on 3DBenchy
/// without them). quiet_cgal() makes sure CGAL prints nothing: its warnings go to a silent
/// handler (library code never prints) and its errors throw.

#include "repair/mesh_repair.hpp"

namespace vgrade::repair::cgal {

/// repair/mesh_repair.hpp's repair_mesh and find_self_intersections, as the module has them
/// (repair/cgal/mesh_repair.cpp, repair/cgal/self_intersections.cpp).
TriangleMesh repair_mesh(const TriangleMesh& mesh, const RepairOptions& options,
                         RepairReport* report);
SelfIntersections find_self_intersections(const TriangleMesh& mesh);

}  // namespace vgrade::repair::cgal

namespace vgrade::repair::cgal::detail {

/// Installs the silent handlers once per process (thread-safe).
void quiet_cgal();

}  // namespace vgrade::repair::cgal::detail
