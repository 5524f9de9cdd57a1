# The `vgrade` Python module (docs/python.md): pybind11 bindings of the pipeline functions the
# vgrade executable calls. Built as build/<preset>/python/vgrade.<abi>.so; put that folder on
# PYTHONPATH.
pybind11_add_module(vgrade_python MODULE module.cpp py_job.cpp py_mesh.cpp py_fields.cpp
                    py_run.cpp)
set_target_properties(vgrade_python PROPERTIES OUTPUT_NAME vgrade
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(vgrade_python PRIVATE vgrade::pipeline vgrade::io vgrade::engine
                      vgrade::fields vgrade::core Python3::NumPy)
target_compile_definitions(vgrade_python PRIVATE VGRADE_VERSION="${PROJECT_VERSION}")
vgrade_target_options(vgrade_python)

if(VGRADE_BUILD_TESTS)
  # One CTest test per pytest file, so ctest -j runs them side by side.
  file(GLOB VGRADE_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${VGRADE_PYTHON_TESTS})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(python.${name} PROPERTIES
        ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;VGRADE_BINARY=$<TARGET_FILE:vgrade>;VGRADE_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg"
        LABELS python)
  endforeach()
endif()
