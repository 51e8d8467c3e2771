# Spatial localization: the exact model's Jacobians and the pose solver (SPEC §3, §4, §7).
syclop_add_test(test_algo_solver
  SOURCES test_exact_jacobians.cpp test_pose_solver.cpp test_survey.cpp
  LIBS syclop_test_fixtures)

# Its own binary: it replaces the global allocation functions to count them.
syclop_add_test(test_algo_solver_alloc
  SOURCES test_solver_allocation.cpp
  LIBS syclop_test_fixtures syclop_alloc_counter)
