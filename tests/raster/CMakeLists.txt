cl_test(cl_raster_tests
  SOURCES raster_clip_test.cpp raster_setup_test.cpp raster_interp_test.cpp raster_render_test.cpp
          raster_texture_test.cpp raster_scene_files_test.cpp
  LIBS cl_raster cl_raytrace cl_image cl_scene)
# Timing of the 1M-triangle scene (not a ctest): raster_bench [threads].
add_executable(raster_bench raster_bench.cpp)
target_link_libraries(raster_bench PRIVATE cl_fp_strict cl_warnings cl_raster cl_scene)
