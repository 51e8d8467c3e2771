# Unit tests of algo. Each area has its own test binary.
add_library(syclop_test_fixtures STATIC model_fixtures.cpp)
target_link_libraries(syclop_test_fixtures PUBLIC syclop::algo)

syclop_add_test(test_algo_model
  SOURCES test_worked_examples.cpp test_jacobians.cpp test_exact_model.cpp test_visibility.cpp
  LIBS syclop_test_fixtures)

# Further areas (renderer, Hausdorff, solver, ...) each bring a CMakeLists.txt in a subfolder.
file(GLOB children LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()
