# A project outside the vgrade tree that uses an installed vgrade through its package config
# (tests/install/test_install.sh builds it against a `cmake --install` prefix).
cmake_minimum_required(VERSION 3.25)
project(vgrade_consumer LANGUAGES CXX)

find_package(vgrade 0.1 CONFIG REQUIRED)

add_executable(vgrade_consumer main.cpp "${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp")
target_link_libraries(vgrade_consumer PRIVATE vgrade::pipeline)

# One translation unit that includes every installed header: an installed header that needs
# one that is not installed (or a dependency the package does not bring) fails to compile.
get_target_property(vgrade_include_dirs vgrade::core INTERFACE_INCLUDE_DIRECTORIES)
list(GET vgrade_include_dirs 0 vgrade_include_dir)
file(GLOB_RECURSE vgrade_headers RELATIVE "${vgrade_include_dir}" "${vgrade_include_dir}/*.hpp")
list(LENGTH vgrade_headers vgrade_header_count)
if(vgrade_header_count EQUAL 0)
  message(FATAL_ERROR "no headers under ${vgrade_include_dir}")
endif()
set(all_headers "// ${vgrade_header_count} installed headers\n")
foreach(header IN LISTS vgrade_headers)
  string(APPEND all_headers "#include \"${header}\"\n")
endforeach()
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp" "${all_headers}")
target_compile_definitions(vgrade_consumer PRIVATE
    VGRADE_INSTALLED_HEADERS=${vgrade_header_count})
