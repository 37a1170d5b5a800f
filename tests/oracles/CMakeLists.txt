# Integration tests with the real POV-Ray and Blender binaries (label `oracle`), plus the process
# runner they stand on.
cl_test(cl_oracle_tests SOURCES oracles_process_test.cpp oracles_calibration_test.cpp oracles_failure_test.cpp oracles_settings_test.cpp oracles_cache_test.cpp
        LIBS cl_suite nlohmann_json::nlohmann_json LABELS oracle)
target_compile_definitions(cl_oracle_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_oracle_tests crosslight)
set_tests_properties(cl_oracle_tests PROPERTIES TIMEOUT 1200)

# The oracles on scenes/stress/ (calibration scenes scaled by 1e-3 and 1e3): a test of their
# own, since its ~11 Blender renders would crowd cl_oracle_tests' timeout.
cl_test(cl_oracle_scale_tests SOURCES oracles_scale_test.cpp LIBS cl_suite LABELS oracle)
set_tests_properties(cl_oracle_scale_tests PROPERTIES TIMEOUT 1200)
