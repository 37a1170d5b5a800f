# The ray tracer: Embree 3 scene (triangles) plus exact analytic user geometry (spheres, quads,
# boxes, CSG), the Whitted `raytrace` method and the `pathtrace` method. The ONLY library that
# links Embree.
add_library(cl_raytrace intersect.cpp csg.cpp embree_scene.cpp whitted.cpp pathtrace.cpp ao.cpp
            texturing.cpp)
target_link_libraries(cl_raytrace PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_raytrace PUBLIC cl_shading cl_scene cl_base PRIVATE embree)
