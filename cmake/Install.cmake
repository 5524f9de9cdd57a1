# `cmake --install` and CPack (docs/install.md). Included last by the top-level CMakeLists so
# that every target it installs exists, the Python module (python/, when built) included.
#
#   bin/vgrade                                the CLI, RPATH $ORIGIN/../<libdir>
#   <libdir>/libvgrade_<lib>.so.<major.minor>  the seven libraries (Runtime), .so links (Development)
#   <libdir>/libvgrade_vdb.so                  the OpenVDB module vgrade_fields loads on first use
#   <libdir>/libvgrade_3mf.so                  the 3MF module vgrade_io loads on first use
#   <libdir>/libvgrade_cgal.so                 the CGAL module vgrade_repair loads on first use
#   <libdir>/libvgrade_exr.so                  the OpenEXR module vgrade_io loads on first use
#   <libdir>/libvgrade_ply.so                  the PLY module (OpenMesh) vgrade_io loads on first use
#   include/vgrade/<lib>/*.hpp                 public headers: #include "core/mesh.hpp"
#   <libdir>/cmake/vgrade/                     find_package(vgrade CONFIG): vgrade::core ... pipeline
#   share/man/man1/vgrade.1                    generated from `vgrade --help` at build time
#   lib/python3/dist-packages/                 the Python module, where Debian's python3 finds it
include(CMakePackageConfigHelpers)

set(VGRADE_LIBRARIES core fields engine repair io render pipeline)
set(VGRADE_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/vgrade")
set(VGRADE_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where the Python module is installed, relative to the prefix (Debian's python3 path)")

# Relative RPATHs, so an installed tree works wherever it is unpacked (`dpkg-deb -x`).
file(RELATIVE_PATH _vgrade_bin_to_lib "/p/${CMAKE_INSTALL_BINDIR}" "/p/${CMAKE_INSTALL_LIBDIR}")
file(RELATIVE_PATH _vgrade_py_to_lib "/p/${VGRADE_PYTHON_INSTALL_DIR}" "/p/${CMAKE_INSTALL_LIBDIR}")

set(_vgrade_library_targets)
foreach(lib IN LISTS VGRADE_LIBRARIES)
  list(APPEND _vgrade_library_targets vgrade_${lib})
  set_target_properties(vgrade_${lib} PROPERTIES EXPORT_NAME ${lib})
  if(BUILD_SHARED_LIBS)
    # 0.x: any minor release may change the ABI.
    set_target_properties(vgrade_${lib} PROPERTIES
        VERSION ${PROJECT_VERSION}
        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
        INSTALL_RPATH "$ORIGIN")
  endif()
endforeach()
set_target_properties(vgrade PROPERTIES INSTALL_RPATH "$ORIGIN/${_vgrade_bin_to_lib}")

install(TARGETS vgrade RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT Runtime)
# The modules (cmake/VgradeOptions.cmake vgrade_add_module), beside the libraries that load
# them, which look for them there: the OpenVDB module (fields/vdb_module.hpp), the 3MF, OpenEXR
# and PLY modules (io/project_3mf_module.hpp, io/exr_module.hpp, io/ply_module.hpp) and the CGAL
# module (repair/repair_module.hpp). A static build has none.
foreach(module vgrade_vdb vgrade_3mf vgrade_exr vgrade_ply vgrade_cgal)
  if(TARGET ${module})
    set_target_properties(${module} PROPERTIES INSTALL_RPATH "$ORIGIN")
    install(TARGETS ${module} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT Runtime)
  endif()
endforeach()
install(TARGETS ${_vgrade_library_targets} EXPORT vgradeTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT Runtime
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT Runtime
                NAMELINK_COMPONENT Development
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT Development)

# Public headers. A header whose \file comment says it is "Private to" or "Internal to" its
# library, and the adapter over a PRIVATE dependency (Clipper), are not installed:
# they need headers the package does not promise. No installed header includes one (the
# install test compiles every installed header against the installed tree).
set(VGRADE_ADAPTER_HEADERS engine/polygon_ops.hpp)
foreach(lib IN LISTS VGRADE_LIBRARIES)
  file(GLOB _headers RELATIVE "${PROJECT_SOURCE_DIR}" CONFIGURE_DEPENDS
       "${PROJECT_SOURCE_DIR}/${lib}/*.hpp")
  foreach(header IN LISTS _headers)
    file(READ "${PROJECT_SOURCE_DIR}/${header}" _head LIMIT 600)
    if(header IN_LIST VGRADE_ADAPTER_HEADERS OR _head MATCHES "\n/// (Private|Internal) to ")
      continue()
    endif()
    install(FILES "${PROJECT_SOURCE_DIR}/${header}"
            DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/vgrade/${lib}" COMPONENT Development)
  endforeach()
endforeach()

# The package config: vgrade::<lib> targets and what their interfaces need.
install(EXPORT vgradeTargets NAMESPACE vgrade:: DESTINATION ${VGRADE_CMAKE_INSTALL_DIR}
        COMPONENT Development)
configure_package_config_file(cmake/vgradeConfig.cmake.in
    "${PROJECT_BINARY_DIR}/vgradeConfig.cmake" INSTALL_DESTINATION ${VGRADE_CMAKE_INSTALL_DIR})
write_basic_package_version_file("${PROJECT_BINARY_DIR}/vgradeConfigVersion.cmake"
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/vgradeConfig.cmake"
              "${PROJECT_BINARY_DIR}/vgradeConfigVersion.cmake"
        DESTINATION ${VGRADE_CMAKE_INSTALL_DIR} COMPONENT Development)

# The man page, from the help of the command and of every subcommand.
set(_vgrade_man_page "${PROJECT_BINARY_DIR}/man/vgrade.1")
add_custom_command(OUTPUT "${_vgrade_man_page}"
    COMMAND bash "${PROJECT_SOURCE_DIR}/cmake/make_man_page.sh" "$<TARGET_FILE:vgrade>"
            "${_vgrade_man_page}"
    DEPENDS vgrade "${PROJECT_SOURCE_DIR}/cmake/make_man_page.sh"
    COMMENT "Generating man/vgrade.1 from vgrade --help" VERBATIM)
add_custom_target(vgrade_man_page ALL DEPENDS "${_vgrade_man_page}")
install(FILES "${_vgrade_man_page}" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1" COMPONENT Runtime)

# The Python module (python/, built with VGRADE_BUILD_PYTHON): one extension module named
# vgrade, so it goes straight into dist-packages (`import vgrade`).
if(TARGET vgrade_python)
  set_target_properties(vgrade_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_vgrade_py_to_lib}")
  install(TARGETS vgrade_python LIBRARY DESTINATION "${VGRADE_PYTHON_INSTALL_DIR}"
          COMPONENT Runtime)
endif()

# CPack: `cpack -G DEB` in the build folder makes vgrade_<version>_<arch>.deb (one package with
# the CLI, the libraries, the headers, the CMake package, the man page and the Python module).
set(CPACK_PACKAGE_NAME vgrade)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "vgrade")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_CONTACT "vgrade maintainers <vgrade@localhost>" CACHE STRING
    "Maintainer field of the .deb")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# The synopsis is CPACK_PACKAGE_DESCRIPTION_SUMMARY; this is the extended description (CPack
# indents each line; an empty line separates paragraphs).
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "vgrade slices a build mesh into toolpaths, turns child and
settings meshes into signed-distance and parameter fields, grades every toolpath
segment from them and writes machine code (DED melt-pool set-points, laser power
or FDM extrusion).

This package holds the vgrade command and its man page, the shared libraries,
their headers and CMake package (find_package(vgrade CONFIG)) and, when built,
the Python module.")
# Depends: the packages of the shared libraries the binaries need, found by dpkg-shlibdeps
# (dpkg-dev); the package's own libraries are found through their RPATH.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The font every picture's text is set in (render/figure.hpp) is a file, not a library.
set(_vgrade_deb_depends fonts-dejavu-core)
if(TARGET vgrade_python)
  # An extension module does not link libpython, so dpkg-shlibdeps cannot see the interpreter.
  math(EXPR _vgrade_python_next "${Python3_VERSION_MINOR} + 1")
  list(APPEND _vgrade_deb_depends
       "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR})"
       "python3 (<< ${Python3_VERSION_MAJOR}.${_vgrade_python_next})")
  if(Python3_NumPy_FOUND)
    list(APPEND _vgrade_deb_depends python3-numpy)
  endif()
endif()
list(JOIN _vgrade_deb_depends ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
# What find_package(vgrade) consumers need besides (the public dependencies' headers).
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cmake, libtbb-dev, nlohmann-json3-dev")
include(CPack)
