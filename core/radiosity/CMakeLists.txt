# Radiosity: meshing into patches and elements, form factors (Lambert contour, ray cast with
# Embree visibility through cl_raytrace, hemicube faces drawn by cl_raster's depth stage),
# Jacobi / Gauss-Seidel / Southwell / direct (Eigen) solvers, Gouraud reconstruction and the
# `radiosity` method.
add_library(cl_radiosity form_factor.cpp hemicube.cpp solver.cpp radiosity.cpp)
target_link_libraries(cl_radiosity PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_radiosity PUBLIC cl_raytrace cl_raster cl_shading cl_scene cl_base PRIVATE Eigen3::Eigen)
