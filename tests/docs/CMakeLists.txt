# Every document the repository cites is in the repository (issue 18): .md paths, their sections,
# stiff-case IDs, no references outside the repository. Reads the source tree; renders nothing.
cl_test(cl_docs_tests SOURCES docs_citations_test.cpp)
