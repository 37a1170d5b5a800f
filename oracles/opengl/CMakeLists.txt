# The OpenGL oracle: the adapter (opengl.*) runs the drawing program crosslight-gl (gl_main.cpp,
# OpenGL 4.5 core on Mesa llvmpipe through OSMesa) as a separate process, so a crashing or
# hanging driver cannot take the caller down. Debian package: libosmesa6-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

add_executable(crosslight-gl gl_main.cpp)
target_link_libraries(crosslight-gl PRIVATE cl_fp_strict cl_warnings)
# cl_raster for culls_back_faces only: which objects are culled is one decision for the twins.
target_link_libraries(crosslight-gl PRIVATE cl_oracle_common cl_raster cl_scene cl_shading cl_shadows cl_image PkgConfig::OSMESA
                                            nlohmann_json::nlohmann_json fmt::fmt)
# Beside the crosslight CLI (reports/), where opengl_helper() looks first after $CROSSLIGHT_GL.
set_target_properties(crosslight-gl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/reports)

add_library(cl_oracle_opengl opengl.cpp)
target_link_libraries(cl_oracle_opengl PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_oracle_opengl PUBLIC cl_oracle_common PRIVATE cl_raster cl_shading cl_shadows nlohmann_json::nlohmann_json fmt::fmt)
# The build tree's helper, the last place opengl_helper() looks (tests run from their own folder).
target_compile_definitions(cl_oracle_opengl PRIVATE CL_GL_HELPER_BUILD_PATH="$<TARGET_FILE:crosslight-gl>")
add_dependencies(cl_oracle_opengl crosslight-gl)
