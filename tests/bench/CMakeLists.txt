# Benchmarks (ARCHITECTURE.md "Performance"): measured, not asserted, so cl_bench is NOT a ctest test.
# Only cl_bench_smoke is: it runs fast cases so the binary is known to run (one Embree case and
# the 64 x 64 variant of the raster-vs-llvmpipe fill case, which runs crosslight-gl: label oracle).
find_package(benchmark REQUIRED)

add_executable(cl_bench bench_main.cpp raster_bench.cpp)
target_link_libraries(cl_bench PRIVATE cl_fp_strict cl_warnings)
# embree directly: the bare-Embree bound builds its own device and scene (bench only).
target_link_libraries(cl_bench PRIVATE cl_raytrace cl_oracle_povray cl_metrics embree
                      benchmark::benchmark fmt::fmt)
# raster_bench.cpp: our raster method against the opengl oracle's crosslight-gl (found by
# opengl_helper(), which knows the build tree's copy), on the repo's raster scenes.
target_link_libraries(cl_bench PRIVATE cl_raster cl_oracle_opengl cl_scene cl_image
                      nlohmann_json::nlohmann_json)
target_compile_definitions(cl_bench PRIVATE
                           CL_BENCH_SCENE_DIR="${PROJECT_SOURCE_DIR}/scenes/raster")

add_test(NAME cl_bench_smoke
         COMMAND cl_bench --benchmark_min_time=0.01
                 "--benchmark_filter=^BM_EmbreeBare_Intersect16/|^BM_Raster/fill/64/|^BM_GL/fill/64/")
set_tests_properties(cl_bench_smoke PROPERTIES LABELS "bench;smoke;oracle" TIMEOUT 120)

# --ratios FILE: the seven ratio names as one JSON object (check_ratios.cmake says what it runs).
add_test(NAME cl_bench_ratios
         COMMAND ${CMAKE_COMMAND} -DCL_BENCH=$<TARGET_FILE:cl_bench>
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cl_bench_ratios.json
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_ratios.cmake)
set_tests_properties(cl_bench_ratios PROPERTIES LABELS "bench;smoke" TIMEOUT 120)
