# The Blender oracles (cycles, eevee, workbench): one fixed Python loader (loader.py) that reads
# a JSON description. The script is compiled into the binary, so the loader that runs is always
# the one this build was made with; it is written into each render's work folder.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/loader.py CL_BLENDER_LOADER_TEXT)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/loader_script.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/loader_script.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/loader.py)
add_library(cl_oracle_blender blender.cpp ${CMAKE_CURRENT_BINARY_DIR}/loader_script.cpp)
target_link_libraries(cl_oracle_blender PRIVATE cl_fp_strict cl_warnings)
target_include_directories(cl_oracle_blender PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cl_oracle_blender PUBLIC cl_oracle_common PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
