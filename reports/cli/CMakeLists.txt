# The crosslight program: argument parsing and one function per verb over the suite library.
add_executable(crosslight main.cpp commands.cpp cache_command.cpp)
target_link_libraries(crosslight PRIVATE cl_fp_strict cl_warnings)
target_compile_definitions(crosslight PRIVATE CROSSLIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(crosslight PRIVATE cl_suite CLI11::CLI11 fmt::fmt)
# build/<preset>/reports/crosslight is the path the scripts, the tests and the docs use, and the
# opengl oracle looks for crosslight-gl beside it.
set_target_properties(crosslight PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/reports)
add_dependencies(crosslight crosslight-gl) # the opengl oracle runs it from beside crosslight
