cl_test(cl_raytrace_tests
  SOURCES raytrace_intersect_test.cpp raytrace_csg_test.cpp raytrace_render_test.cpp
          raytrace_calibration_test.cpp raytrace_pathtrace_test.cpp raytrace_texture_test.cpp
          raytrace_watertight_test.cpp raytrace_calibration_files_test.cpp
  LIBS cl_raytrace cl_oracle_analytic cl_metrics)
# The ao method against the analytic AO closed forms, judged by the report's bias_z (cl_suite).
cl_test(cl_ao_tests SOURCES raytrace_ao_test.cpp
  LIBS cl_raytrace cl_oracle_analytic cl_suite)
