set(_shadows_sources shadows_light_space_test.cpp shadows_map_test.cpp shadows_volume_test.cpp
                     shadows_planar_test.cpp shadows_scenes_test.cpp)
set(_shadows_libs cl_shadows cl_raytrace)
# Maps rendered with the raster method's pipeline stages, once that library exists.
if(TARGET cl_raster)
  list(APPEND _shadows_sources shadows_raster_depth_test.cpp shadows_raster_method_test.cpp)
  list(APPEND _shadows_libs cl_raster)
endif()
cl_test(cl_shadows_tests SOURCES ${_shadows_sources} LIBS ${_shadows_libs})
if(TARGET cl_raster)
  target_compile_definitions(cl_shadows_tests PRIVATE CL_HAVE_RASTER=1)
endif()
# Error-vs-map-size table (not a ctest): shadow_map_table [scene.toml].
if(TARGET cl_raster)
  add_executable(shadow_map_table shadow_map_table.cpp)
  target_link_libraries(shadow_map_table PRIVATE cl_raster cl_raytrace cl_scene)
  target_compile_definitions(shadow_map_table PRIVATE CL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
