# The only library in core that links OpenImageIO.
add_library(cl_image image.cpp image_io.cpp color.cpp texture.cpp)
target_link_libraries(cl_image PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_image PUBLIC cl_math PRIVATE OpenImageIO::OpenImageIO)
