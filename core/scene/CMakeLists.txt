# Scene model, TOML loader, OBJ meshes, tessellation, the method interface and the planner.
add_library(cl_scene scene.cpp knob.cpp method.cpp planner.cpp limits.cpp loader.cpp tessellate.cpp obj.cpp)
target_link_libraries(cl_scene PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_scene PUBLIC cl_math cl_image PRIVATE tomlplusplus::tomlplusplus tinyobjloader::tinyobjloader)
