# The simulator's algo parts: BVH, renderer physics and determinism, the camera (motion, optics,
# sensor response), X-corner refinement.
syclop_add_test(test_algo_render
  SOURCES test_bvh.cpp test_renderer.cpp test_sensor_response.cpp test_xcorner.cpp
  LIBS syclop::algo)
