syclop_add_test(test_algo_model
  SOURCES test_worked_examples.cpp test_jacobians.cpp test_exact_model.cpp test_visibility.cpp
          model_fixtures.cpp
  LIBS syclop::algo)
