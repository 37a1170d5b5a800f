set(_raster_sources)
foreach(_f raster_clip_test.cpp raster_setup_test.cpp raster_interp_test.cpp
           raster_render_test.cpp raster_texture_test.cpp raster_scene_files_test.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
    list(APPEND _raster_sources ${_f})
  endif()
endforeach()
cl_test(cl_raster_tests SOURCES ${_raster_sources} LIBS cl_raster cl_raytrace cl_image cl_scene)
# Timing of the 1M-triangle scene (not a ctest): raster_bench [threads].
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/raster_bench.cpp)
  add_executable(raster_bench raster_bench.cpp)
  target_link_libraries(raster_bench PRIVATE cl_raster cl_scene)
endif()
