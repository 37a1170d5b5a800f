set(_rt_sources raytrace_intersect_test.cpp raytrace_csg_test.cpp raytrace_render_test.cpp
                raytrace_calibration_test.cpp raytrace_pathtrace_test.cpp
                raytrace_texture_test.cpp raytrace_watertight_test.cpp)
# The scene files are checked only once the TOML loader is part of cl_scene.
if(EXISTS ${PROJECT_SOURCE_DIR}/core/scene/loader.cpp)
  list(APPEND _rt_sources raytrace_calibration_files_test.cpp)
endif()
cl_test(cl_raytrace_tests SOURCES ${_rt_sources} LIBS cl_raytrace cl_oracle_analytic cl_metrics)
