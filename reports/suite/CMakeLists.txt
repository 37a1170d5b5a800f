# The suite: the plan of scene x method x oracle cells, their verdicts, studies and metamorphic
# relations, and the outputs a run writes (HTML, results.json, JUnit, the SQLite history).
add_library(cl_suite results.cpp shard.cpp external.cpp breakpoint.cpp evaluate.cpp metamorphic.cpp registry.cpp suite.cpp html.cpp junit.cpp
                     outputs.cpp history.cpp study.cpp statistics.cpp convergence.cpp)
target_link_libraries(cl_suite PRIVATE cl_fp_strict cl_warnings)
target_compile_definitions(cl_suite PRIVATE CROSSLIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(cl_suite
  PUBLIC cl_metrics cl_scene cl_oracle_common nlohmann_json::nlohmann_json
         cl_raytrace cl_raster cl_radiosity cl_oracle_analytic cl_oracle_povray cl_oracle_blender
         cl_oracle_opengl
  PRIVATE SQLite::SQLite3 fmt::fmt tomlplusplus::tomlplusplus)
