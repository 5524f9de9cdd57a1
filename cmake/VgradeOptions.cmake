# Per-target settings; no directory-wide flags.
function(vgrade_target_options target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -ffp-contract=off)
  # The static libraries are linked into the Python extension module too.
  if(VGRADE_BUILD_PYTHON)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  if(VGRADE_SANITIZE)
    # -O1: a Debug -O0 build makes the geometry tests ~5x slower under ASan for no better report.
    # -fno-sanitize-recover: undefined behaviour fails the test instead of printing and going on.
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                           -fno-sanitize-recover=undefined -O1
                           # GCC 12 at -O1 with ASan flags std::regex and std::function
                           # internals as maybe-uninitialized (false positives in libstdc++).
                           -Wno-maybe-uninitialized)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()
