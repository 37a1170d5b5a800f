# Scene model, TOML loader, OBJ meshes, tessellation, the method interface and the planner.
set(_scene_sources scene.cpp knob.cpp method.cpp planner.cpp limits.cpp)
foreach(_f loader.cpp tessellate.cpp obj.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
    list(APPEND _scene_sources ${_f})
  endif()
endforeach()
add_library(cl_scene ${_scene_sources})
target_link_libraries(cl_scene PUBLIC cl_math cl_image PRIVATE tomlplusplus::tomlplusplus tinyobjloader::tinyobjloader)
