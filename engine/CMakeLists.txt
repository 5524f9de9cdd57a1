# Slicing, toolpath planning and grading. No file I/O.
file(GLOB VGRADE_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vgrade_engine ${VGRADE_ENGINE_SOURCES})
add_library(vgrade::engine ALIAS vgrade_engine)
target_link_libraries(vgrade_engine PUBLIC vgrade::fields vgrade::core
                      PRIVATE PkgConfig::POLYCLIPPING)
vgrade_target_options(vgrade_engine)
