# Every document the repository cites is in the repository (issue 18): .md paths, their sections,
# stiff-case IDs, no references outside the repository. Reads the source tree; renders nothing.
cl_test(cl_docs_tests SOURCES docs_citations_test.cpp)

# Formatting is checked, not hoped for (CONTRIBUTING.md "Formatting and naming"): every C++ file
# as clang-format 14 lays it out. Reads the source tree; ~5 s.
find_program(CL_CLANG_FORMAT NAMES clang-format-14 REQUIRED)
add_test(NAME cl_format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR} ${CL_CLANG_FORMAT})
set_tests_properties(cl_format_check PROPERTIES LABELS unit)

# No function in core/, oracles/ or reports/ longer than 80 lines without a reason written above
# it (CONTRIBUTING.md "Structure": 80 lines is about a screenful). Pure Python over
# the sources, renders nothing; ~1 s.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cl_long_functions
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/long_functions.py --check 80 core oracles reports
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cl_long_functions PROPERTIES LABELS unit)
