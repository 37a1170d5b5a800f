# reports: the top of the dependency arrows, core <- oracles <- reports. One sub-folder per
# library: metrics (cl_metrics: image comparison), suite (cl_suite: plans, runs, verdicts,
# studies, HTML / results.json / JUnit, the SQLite history) and cli (the crosslight program).
add_subdirectory(metrics)
add_subdirectory(suite)
add_subdirectory(cli)
