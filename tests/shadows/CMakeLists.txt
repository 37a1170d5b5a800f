# Shadow maps, volumes and planar shadows; maps rendered by ray casting and by the raster
# method's pipeline stages.
cl_test(cl_shadows_tests
  SOURCES shadows_light_space_test.cpp shadows_map_test.cpp shadows_volume_test.cpp
          shadows_planar_test.cpp shadows_scenes_test.cpp shadows_raster_depth_test.cpp
          shadows_raster_method_test.cpp
  LIBS cl_shadows cl_raytrace cl_raster)
# Error-vs-map-size table (not a ctest): shadow_map_table [scene.toml].
add_executable(shadow_map_table shadow_map_table.cpp)
target_link_libraries(shadow_map_table PRIVATE cl_fp_strict cl_warnings cl_raster cl_raytrace cl_scene)
target_compile_definitions(shadow_map_table PRIVATE CL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
