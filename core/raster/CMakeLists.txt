# The rasterization pipeline (the `raster` method): clipping, fixed-point edge functions,
# z-buffer / painter, flat / Gouraud / Phong shading with the shared lighting models, textures,
# and its shadow passes (depth-only maps, stencil volumes, planar) on core/shadows.
# simd_rows.cpp: edge functions and depth several samples at once with Google Highway
# (libhwy-dev), every x86 target compiled in and the best chosen at run time.
find_package(hwy REQUIRED)
add_library(cl_raster pipeline.cpp simd_rows.cpp shading.cpp shadow_pass.cpp raster.cpp)
target_link_libraries(cl_raster PRIVATE cl_fp_strict cl_warnings hwy::hwy)
target_link_libraries(cl_raster PUBLIC cl_shadows cl_shading cl_scene cl_image cl_base cl_math)
