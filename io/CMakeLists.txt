# File formats only: meshes, the job and sweep JSON, G-code, EXR. The 3MF reader is in io/m3mf/,
# the module libvgrade_3mf.so that vgrade_io loads with dlopen the first time a 3MF file is read
# (io/project_3mf_module.hpp), so a process that reads none never maps lib3mf, libzip or
# libcrypto; the EXR writer and reader are in io/exr/, the module libvgrade_exr.so, loaded the
# first time an EXR file is written or read (io/exr_module.hpp), the only code that links
# OpenEXR; OpenMesh's PLY reader is in io/ply/, the module libvgrade_ply.so, loaded for the
# first PLY body read (io/ply_module.hpp). A static build links all three into vgrade_io instead.
file(GLOB VGRADE_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB VGRADE_3MF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/m3mf/*.cpp)
file(GLOB VGRADE_EXR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exr/*.cpp)
file(GLOB VGRADE_PLY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ply/*.cpp)
add_library(vgrade_io ${VGRADE_IO_SOURCES})
add_library(vgrade::io ALIAS vgrade_io)
# nlohmann_json is public: io/json_checks.hpp and io/json_limits.hpp include it.
target_link_libraries(vgrade_io PUBLIC vgrade::engine vgrade::fields vgrade::core
                      nlohmann_json::nlohmann_json)
target_compile_definitions(vgrade_io PRIVATE VGRADE_VERSION="${PROJECT_VERSION}")
vgrade_target_options(vgrade_io)

# The 3MF module (cmake/VgradeOptions.cmake vgrade_add_module): the io headers it includes are
# plain structs and an abstract class; its functions are in namespace vgrade::io::m3mf or
# file-local.
vgrade_add_module(vgrade_3mf LOADER vgrade_io PREFIX VGRADE_3MF SOURCES ${VGRADE_3MF_SOURCES}
                  LIBRARIES PkgConfig::LIB3MF PkgConfig::LIBZIP PkgConfig::EXPAT)
# The OpenEXR module likewise (io/exr_module.hpp): functions in namespace vgrade::io::exr.
vgrade_add_module(vgrade_exr LOADER vgrade_io PREFIX VGRADE_EXR SOURCES ${VGRADE_EXR_SOURCES}
                  LIBRARIES OpenEXR::OpenEXR)
# The PLY module likewise (io/ply_module.hpp): OpenMesh's reader for PLY bodies, in namespace
# vgrade::io::ply.
vgrade_add_module(vgrade_ply LOADER vgrade_io PREFIX VGRADE_PLY SOURCES ${VGRADE_PLY_SOURCES}
                  LIBRARIES OpenMeshCore)
