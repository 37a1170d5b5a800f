# The POV-Ray 3.7 oracle: SDL writer (sdl.*) and the process-running adapter (povray.*).
add_library(cl_oracle_povray sdl.cpp povray.cpp)
target_link_libraries(cl_oracle_povray PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_oracle_povray PUBLIC cl_oracle_common PRIVATE fmt::fmt)
