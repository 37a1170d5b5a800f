add_library(cl_math transform.cpp)
target_link_libraries(cl_math PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_math PUBLIC cl_base)
