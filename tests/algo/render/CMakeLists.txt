# The simulator's algo parts: BVH, renderer physics and determinism, the camera (motion, optics,
# sensor response), X-corner refinement, what a pose sees of a landmark.
syclop_add_test(test_algo_render
  SOURCES test_bvh.cpp test_renderer.cpp test_sensor_response.cpp test_xcorner.cpp
          test_landmark_sight.cpp
  LIBS syclop::algo syclop_test_fixtures)
