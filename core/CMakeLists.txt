# core: our own renderers and everything they stand on. One folder = one library;
# dependencies point downwards only (base <- math <- image <- scene <- shading <- renderers).
add_subdirectory(base)
add_subdirectory(math)
add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(shading)
add_subdirectory(raytrace)
add_subdirectory(raster)
add_subdirectory(shadows)
add_subdirectory(radiosity)
