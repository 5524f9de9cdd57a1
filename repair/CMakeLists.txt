# Mesh repair and self-intersection search over CGAL's Polygon Mesh Processing. CGAL (its
# headers, GMP/MPFR and -frounding-math) is private to the CGAL module, repair/cgal/, the
# library libvgrade_cgal.so that vgrade_repair loads with dlopen the first time a mesh is
# repaired or searched (repair/repair_module.hpp): a process that does neither never maps it.
# repair/mesh_repair.hpp is the one interface, and nothing else includes a CGAL header. A
# static build links the module's code into vgrade_repair instead.
file(GLOB VGRADE_CGAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cgal/*.cpp)
add_library(vgrade_repair mesh_repair.cpp)
add_library(vgrade::repair ALIAS vgrade_repair)
target_link_libraries(vgrade_repair PUBLIC vgrade::core)
target_compile_definitions(vgrade_repair PRIVATE VGRADE_VERSION="${PROJECT_VERSION}")
vgrade_target_options(vgrade_repair)

# The CGAL module (cmake/VgradeOptions.cmake vgrade_add_module): the repair headers it includes
# are plain structs and an abstract class; its functions are in namespace vgrade::repair::cgal.
vgrade_add_module(vgrade_cgal LOADER vgrade_repair PREFIX VGRADE_CGAL SOURCES ${VGRADE_CGAL_SOURCES}
                  LIBRARIES CGAL::CGAL)
# CGAL's assertions and preconditions stay on in release builds: they throw where CGAL would
# otherwise crash (repair/cgal/cgal_setup.hpp). CGAL_DEBUG only where CGAL is compiled.
if(TARGET vgrade_cgal)
  target_compile_definitions(vgrade_cgal PRIVATE CGAL_DEBUG)
else()
  set_source_files_properties(${VGRADE_CGAL_SOURCES} PROPERTIES COMPILE_DEFINITIONS CGAL_DEBUG)
endif()
