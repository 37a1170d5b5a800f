# The lighting models shared by every method (ray tracer, rasterizer, OpenGL shaders later):
# BRDFs and empirical models exactly as scenes/FORMAT.md defines them, dielectric optics
# (Fresnel, Snell, TIR), and light evaluation (E_perp per light, area-light strata).
add_library(cl_shading brdf.cpp optics.cpp lights.cpp)
target_link_libraries(cl_shading PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_shading PUBLIC cl_scene cl_math)
