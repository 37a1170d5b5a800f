# End-to-end tests of the crosslight binary: exit codes, diagnostics, outputs, history.
cl_test(cl_cli_tests SOURCES cli_test.cpp cli_cache_test.cpp cli_stability_test.cpp cli_precision_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_tests crosslight)
# Hostile inputs end to end (huge or corrupt textures, overflowing numbers, work limits, EXR
# windows); OpenImageIO directly to write an EXR with an offset data window.
cl_test(cl_cli_inputs_tests SOURCES cli_inputs_test.cpp LIBS cl_suite OpenImageIO::OpenImageIO LABELS cli)
target_compile_definitions(cl_cli_inputs_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_inputs_tests crosslight)
# The study atlas (scenes/studies) end to end: method and oracle studies on one figure.
cl_test(cl_cli_study_tests SOURCES cli_study_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_study_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_study_tests crosslight)
# The history read back: the history verb, the report's trends and changes, flaky re-runs.
cl_test(cl_cli_history_tests SOURCES cli_history_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_history_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_history_tests crosslight)

# [[check.metamorphic]] end to end: exact relations and each relation shown able to fail.
cl_test(cl_cli_metamorphic_tests SOURCES cli_metamorphic_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_metamorphic_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_metamorphic_tests crosslight)

# validate --shard and crosslight merge end to end: merged verdicts equal an unsharded run's.
cl_test(cl_cli_shard_tests SOURCES cli_shard_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_shard_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_shard_tests crosslight)
# External renderers as methods (--renderers): the worked example of tools/renderers end to end.
cl_test(cl_cli_external_tests SOURCES cli_external_test.cpp LIBS cl_suite nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(cl_cli_external_tests PRIVATE CL_CROSSLIGHT_BIN="$<TARGET_FILE:crosslight>")
add_dependencies(cl_cli_external_tests crosslight)
