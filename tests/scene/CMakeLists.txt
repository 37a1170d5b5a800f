# Scene loader (with the malformed-scene corpus in tests/malformed/), OBJ meshes, tessellation.
cl_test(cl_scene_tests SOURCES scene_loader_test.cpp scene_tessellate_test.cpp scene_settings_test.cpp scene_limits_test.cpp scene_knob_test.cpp LIBS cl_scene)
