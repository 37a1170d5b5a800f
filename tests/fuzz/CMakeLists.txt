# libFuzzer targets for the readers of untrusted files: scene TOML, OBJ, PNG and EXR. Built only
# by the `fuzz` preset (clang, CROSSLIGHT_FUZZ=ON, -fsanitize=fuzzer-no-link,address,undefined
# on all of our code; its build preset builds these targets and the libraries they link, no
# tests). tests/fuzz/run_fuzzers.sh seeds the corpora and runs each target for a fixed time.

# The fuzzers' findings (tests/malformed/files/), replayed by every build's unit tests.
cl_test(cl_fuzz_findings_tests SOURCES findings_test.cpp LIBS cl_scene cl_image)
# Under the asan preset (g++) std::string's code is in libstdc++, built without frame pointers:
# LeakSanitizer's fast unwinder stops there, and the OpenImageIO leak in lsan.supp would not
# match. This test is small, so it unwinds fully (appended, so crosslight.sh's options stay).
set_tests_properties(cl_fuzz_findings_tests PROPERTIES
  ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::fast_unwind_on_malloc=0")

option(CROSSLIGHT_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(NOT CROSSLIGHT_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CROSSLIGHT_FUZZ needs clang for libFuzzer: use the fuzz preset")
endif()

add_library(cl_fuzz_util STATIC fuzz_util.cpp)
target_link_libraries(cl_fuzz_util PRIVATE cl_fp_strict cl_warnings)
target_include_directories(cl_fuzz_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(cl_fuzz_util PRIVATE CL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# cl_fuzzer(NAME SOURCE LIBS...): one libFuzzer executable (libFuzzer's main links in here).
function(cl_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE cl_fp_strict cl_warnings cl_fuzz_util ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

cl_fuzzer(cl_fuzz_scene fuzz_scene.cpp cl_scene)
cl_fuzzer(cl_fuzz_obj fuzz_obj.cpp cl_scene)
cl_fuzzer(cl_fuzz_png fuzz_image.cpp cl_image)
target_compile_definitions(cl_fuzz_png PRIVATE CL_FUZZ_EXTENSION=".png")
cl_fuzzer(cl_fuzz_exr fuzz_image.cpp cl_image)
target_compile_definitions(cl_fuzz_exr PRIVATE CL_FUZZ_EXTENSION=".exr")
