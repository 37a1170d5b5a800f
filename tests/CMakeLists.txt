find_package(GTest REQUIRED)

# cl_test(NAME SOURCES... LIBS ... LABELS ...): one GoogleTest executable = one ctest test.
function(cl_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE cl_fp_strict cl_warnings ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    CL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  # One ctest entry per executable, not per TEST: every process that links OpenImageIO pays
  # ~0.7 s of dynamic loading (Debian's OIIO pulls in ~260 libraries), so per-TEST processes
  # would spend most of CI starting up. GoogleTest still prints and names every test.
  add_test(NAME ${name} COMMAND ${name} --gtest_color=no)
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
endfunction()

# One folder of tests per module.
foreach(_dir base math image scene metrics shading raytrace raster shadows radiosity analytic oracles opengl reports cli bench fuzz docs browser slurm)
  add_subdirectory(${_dir})
endforeach()
