# File formats only: meshes, the job and sweep JSON, G-code, EXR.
file(GLOB VGRADE_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vgrade_io ${VGRADE_IO_SOURCES})
add_library(vgrade::io ALIAS vgrade_io)
target_link_libraries(vgrade_io PUBLIC vgrade::engine vgrade::fields vgrade::core
                      PRIVATE OpenMeshCore nlohmann_json::nlohmann_json OpenEXR::OpenEXR)
vgrade_target_options(vgrade_io)
