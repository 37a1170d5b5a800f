# Image comparison metrics (ARCHITECTURE.md "Comparison and statistics"): pixelwise errors, PSNR, SSIM, FLIP, maps.
# Included from reports/CMakeLists.txt; paths are relative to this file so it can be included
# from anywhere.
add_library(cl_metrics ${CMAKE_CURRENT_LIST_DIR}/metrics.cpp ${CMAKE_CURRENT_LIST_DIR}/flip.cpp)
target_link_libraries(cl_metrics PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_metrics PUBLIC cl_image)
