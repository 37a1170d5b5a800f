cl_test(cl_reports_tests SOURCES reports_planner_test.cpp reports_evaluate_test.cpp reports_outputs_test.cpp reports_figure_test.cpp
        reports_statistics_test.cpp reports_convergence_test.cpp reports_knobs_test.cpp reports_breakpoint_test.cpp
        reports_calibration_matrix_test.cpp
        LIBS cl_suite nlohmann_json::nlohmann_json)
