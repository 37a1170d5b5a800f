add_library(cl_base diagnostics.cpp parallel.cpp hash.cpp file_io.cpp)
target_link_libraries(cl_base PRIVATE cl_fp_strict cl_warnings)
target_include_directories(cl_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cl_base PUBLIC fmt::fmt PRIVATE TBB::tbb)
