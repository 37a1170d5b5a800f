# The rasterization pipeline (the `raster` method): clipping, fixed-point edge functions,
# z-buffer / painter, flat / Gouraud / Phong shading with the shared lighting models, textures,
# and its shadow passes (depth-only maps, stencil volumes, planar) on core/shadows.
add_library(cl_raster pipeline.cpp shading.cpp shadow_pass.cpp raster.cpp)
target_link_libraries(cl_raster PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_raster PUBLIC cl_shadows cl_shading cl_scene cl_image cl_base cl_math)
