# libFuzzer targets (clang only): configure with -DVGRADE_BUILD_FUZZERS=ON and a clang
# compiler; scripts/fuzz.sh does that in build/fuzz. The mesh and job readers are compiled
# here with coverage instrumentation; fuzz.sh also passes -fsanitize=fuzzer-no-link in
# CMAKE_CXX_FLAGS so the libraries (vgrade::fields for the expression, image and volume
# targets) carry it too. UB checks are recoverable so that fuzz/ubsan.supp can name the
# reports that are not vgrade's; fuzz.sh sets UBSAN_OPTIONS=halt_on_error=1 with it.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VGRADE_BUILD_FUZZERS needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

function(vgrade_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE vgrade::core ${F_LIBS})
  target_compile_definitions(${name} PRIVATE ${F_DEFS})
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                         -fsanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

# The mesh reader (io/mesh_reader.cpp and its per-format mesh_reader_*.cpp, with the PLY and
# 3MF modules' readers, io/ply/ and io/m3mf/, linked in as a static build does) is compiled once
# for the four mesh targets.
file(GLOB VGRADE_FUZZ_MESH_READER_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/io/mesh_reader*.cpp ${PROJECT_SOURCE_DIR}/io/ply/*.cpp
     ${PROJECT_SOURCE_DIR}/io/m3mf/*.cpp)
set(VGRADE_FUZZ_MESH_LIBS OpenMeshCore PkgConfig::LIB3MF PkgConfig::LIBZIP PkgConfig::EXPAT)
add_library(vgrade_fuzz_mesh_reader OBJECT ${VGRADE_FUZZ_MESH_READER_SOURCES}
            ${PROJECT_SOURCE_DIR}/io/project_3mf.cpp
            ${PROJECT_SOURCE_DIR}/core/atomic_file.cpp ${PROJECT_SOURCE_DIR}/core/mesh.cpp)
target_link_libraries(vgrade_fuzz_mesh_reader PRIVATE vgrade::core ${VGRADE_FUZZ_MESH_LIBS})
target_compile_definitions(vgrade_fuzz_mesh_reader PRIVATE VGRADE_PLY_LINKED VGRADE_3MF_LINKED
                           VGRADE_VERSION="${PROJECT_VERSION}")
target_compile_features(vgrade_fuzz_mesh_reader PRIVATE cxx_std_20)
target_compile_options(vgrade_fuzz_mesh_reader PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                       -fno-omit-frame-pointer -g)
foreach(ext stl obj ply off)
  vgrade_fuzzer(fuzz_mesh_${ext} SOURCES fuzz_mesh.cpp $<TARGET_OBJECTS:vgrade_fuzz_mesh_reader>
                LIBS ${VGRADE_FUZZ_MESH_LIBS} DEFS VGRADE_FUZZ_MESH_EXT=".${ext}")
endforeach()
# The PLY header on its own: the target completes each header with a small body.
vgrade_fuzzer(fuzz_ply_header SOURCES fuzz_ply_header.cpp
              $<TARGET_OBJECTS:vgrade_fuzz_mesh_reader> LIBS ${VGRADE_FUZZ_MESH_LIBS})

# The job reader is io/job_file.cpp and its phases, io/job_file_*.cpp, the settings table and
# its reader (io/settings_*.cpp), the JSON limits and the channel value checks
# (io/gcode_values.cpp: stated values must be writable).
file(GLOB VGRADE_FUZZ_JOB_FILE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/io/job_file*.cpp
     ${PROJECT_SOURCE_DIR}/io/settings_*.cpp ${PROJECT_SOURCE_DIR}/io/json_limits.cpp
     ${PROJECT_SOURCE_DIR}/io/gcode_values.cpp)
vgrade_fuzzer(fuzz_job
              SOURCES fuzz_job.cpp ${VGRADE_FUZZ_JOB_FILE_SOURCES}
                      ${PROJECT_SOURCE_DIR}/core/atomic_file.cpp
                      ${PROJECT_SOURCE_DIR}/io/gcode_dialect.cpp
              LIBS nlohmann_json::nlohmann_json vgrade::engine)

vgrade_fuzzer(fuzz_sweep
              SOURCES fuzz_sweep.cpp ${PROJECT_SOURCE_DIR}/io/sweep.cpp
                      ${VGRADE_FUZZ_JOB_FILE_SOURCES}
                      ${PROJECT_SOURCE_DIR}/core/atomic_file.cpp
                      ${PROJECT_SOURCE_DIR}/io/gcode_dialect.cpp
              LIBS nlohmann_json::nlohmann_json vgrade::engine
              DEFS VGRADE_FUZZ_SWEEP_FOLDER="${PROJECT_SOURCE_DIR}/examples/sweep-esp")

vgrade_fuzzer(fuzz_expression SOURCES fuzz_expression.cpp LIBS vgrade::fields)

# The CLI reader (io/cli_reader.cpp), in memory.
vgrade_fuzzer(fuzz_cli SOURCES fuzz_cli.cpp ${PROJECT_SOURCE_DIR}/io/cli_reader.cpp)

# Image and volume files of `image` and `volume` fields (vgrade::fields). libpng and
# libopenvdb are the system's and not instrumented; OpenVDB's header templates that vgrade
# instantiates (the tree's readers among them) are.
vgrade_fuzzer(fuzz_image SOURCES fuzz_image.cpp LIBS vgrade::fields)
vgrade_fuzzer(fuzz_volume SOURCES fuzz_volume.cpp LIBS vgrade::fields)

# Seeds for fuzz_image and fuzz_volume (a plain program; scripts/fuzz.sh runs it).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE OpenVDB::openvdb PNG::PNG)
target_compile_features(fuzz_make_seeds PRIVATE cxx_std_20)
