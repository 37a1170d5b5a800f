cl_test(cl_radiosity_tests
  SOURCES radiosity_form_factor_test.cpp radiosity_solver_test.cpp radiosity_method_test.cpp
          radiosity_direct_test.cpp radiosity_cornell_table_test.cpp
          radiosity_two_sided_test.cpp radiosity_energy_test.cpp
  LIBS cl_radiosity Eigen3::Eigen)
