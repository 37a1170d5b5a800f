# Independent references. Each oracle is one folder; the table of oracles is reports/registry.cpp.
add_subdirectory(common)
add_subdirectory(analytic)
add_subdirectory(povray)
add_subdirectory(blender)
add_subdirectory(opengl)
