# Image comparison metrics (ARCHITECTURE.md "Comparison and statistics"): pixelwise errors, PSNR,
# SSIM, FLIP, maps. Depends on core's image library only, so tests and tools can link it alone.
add_library(cl_metrics metrics.cpp flip.cpp)
target_link_libraries(cl_metrics PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_metrics PUBLIC cl_image)
