# Spatial localization: the exact model's Jacobians and the pose solver (SPEC §3, §4, §7).
syclop_add_test(test_algo_solver
  SOURCES test_exact_jacobians.cpp test_pose_solver.cpp test_survey.cpp
  LIBS syclop_test_fixtures)
# What a surveyed map costs a pose, against the survey's prediction: 64 seeds of two surveys
# (seconds here, a minute under qemu-user), so label "frames" (host only).
syclop_add_test(test_survey_cost SOURCES test_survey_cost.cpp LABEL frames
                LIBS syclop_test_fixtures)

# Its own binary: it replaces the global allocation functions to count them.
syclop_add_test(test_algo_solver_alloc
  SOURCES test_solver_allocation.cpp
  LIBS syclop_test_fixtures syclop_alloc_counter)
