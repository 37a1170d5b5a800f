# The opengl oracle against closed forms and core/shading, with the real crosslight-gl on Mesa
# llvmpipe (label `oracle`: it runs an external renderer), plus its failure modes; its shadows
# against ray-cast masks and against the raster method (the twin).
cl_test(cl_opengl_tests SOURCES opengl_oracle_test.cpp opengl_shadows_test.cpp opengl_independence_test.cpp
        LIBS cl_oracle_opengl cl_gl_geometry cl_oracle_common cl_raster cl_shadows cl_shading cl_scene cl_image fmt::fmt
        LABELS oracle)
add_dependencies(cl_opengl_tests crosslight-gl)
