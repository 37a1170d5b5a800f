# The report in a real browser (label browser): validate renders tests/browser/scenes (32 x 32
# and 16 x 16, raytrace and raster against the closed form: ~1 s of rendering), cl_wide_report
# writes a page with a full run's 13-column calibration table, and report_test.mjs drives
# Debian's chromium through playwright-core (installed into this folder by crosslight.sh deps
# from the pinned package-lock.json). Chromium's start-up is most of its ~10 s.
add_executable(cl_wide_report wide_report.cpp)
target_link_libraries(cl_wide_report PRIVATE cl_fp_strict cl_warnings cl_suite)
add_test(NAME cl_browser_report
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_browser_test.sh
                 $<TARGET_FILE:crosslight> $<TARGET_FILE:cl_wide_report>
                 ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
# 77: playwright-core or chromium is not installed (the script says how to install them).
set_tests_properties(cl_browser_report PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 120)
