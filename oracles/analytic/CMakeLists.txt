# The closed-form oracle. It deliberately does NOT link core/shading or core/raytrace: an
# oracle that shared the code under test could not catch that code's bugs. It rewrites the
# few formulas it needs (camera rays, Fresnel, light falloff) from scenes/FORMAT.md.
add_library(cl_oracle_analytic analytic.cpp closed_forms.cpp texture.cpp)
target_link_libraries(cl_oracle_analytic PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_oracle_analytic PUBLIC cl_oracle_common)
