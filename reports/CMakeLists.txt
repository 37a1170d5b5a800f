# reports: metrics, verdicts, the suite runner, HTML / JSON / JUnit outputs, the SQLite history,
# and the crosslight CLI. The top of the dependency arrows: core <- oracles <- reports.
include(metrics.cmake)

add_library(cl_reports results.cpp evaluate.cpp metamorphic.cpp registry.cpp suite.cpp html.cpp junit.cpp outputs.cpp
                       history.cpp study.cpp commands.cpp statistics.cpp convergence.cpp)
target_link_libraries(cl_reports PRIVATE cl_fp_strict cl_warnings)
target_compile_definitions(cl_reports PRIVATE CROSSLIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(cl_reports
  PUBLIC cl_metrics cl_scene cl_oracle_common nlohmann_json::nlohmann_json
         cl_raytrace cl_raster cl_radiosity cl_oracle_analytic cl_oracle_povray cl_oracle_blender
         cl_oracle_opengl
  PRIVATE SQLite::SQLite3 fmt::fmt)

add_executable(crosslight main.cpp cache_command.cpp)
target_link_libraries(crosslight PRIVATE cl_fp_strict cl_warnings)
target_compile_definitions(crosslight PRIVATE CROSSLIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(crosslight PRIVATE cl_reports CLI11::CLI11)
add_dependencies(crosslight crosslight-gl) # the opengl oracle runs it from beside crosslight
