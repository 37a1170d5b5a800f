# Shadows for the raster method: light-space setup and shadow maps (depth texels, bias models,
# PCF / Poisson / PCSS lookups), stencil shadow volumes (edge adjacency, silhouettes, extrusion
# to infinity, a ray-cast reference of the stencil count) and planar projection shadows.
# No rasterizer inside: the raster method renders depth with its own pipeline and stores it here.
add_library(cl_shadows light_space.cpp shadow_map.cpp shadow_volume.cpp planar.cpp shadows.cpp)
target_link_libraries(cl_shadows PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_shadows PUBLIC cl_scene cl_math cl_base)
