# The Oracle interface and what every adapter shares: the scene as JSON data, the process
# runner (timeouts, logs, process groups), the content-addressed reference cache, and the
# premultiplied texture files the renderers read.
add_library(cl_oracle_common oracle.cpp scene_json.cpp scene_scale.cpp process.cpp cache.cpp textures.cpp)
target_link_libraries(cl_oracle_common PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_oracle_common PUBLIC cl_scene cl_image PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
