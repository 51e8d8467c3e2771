# Tests: unit tests per layer (label "unit"), CLI tests (label "cli"), benchmarks.
find_package(GTest REQUIRED)
include(GoogleTest)

# syclop_add_test(NAME SOURCES... LIBS ...): a GoogleTest binary whose cases are ctest tests.
function(syclop_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A case that calls GTEST_SKIP (an instruction set this CPU lacks, no IPv6, no namespaces) exits
  # 0; without the expression ctest would count it as passed. Each case runs alone, so the
  # expression cannot hide another case's failure.
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} SKIP_REGULAR_EXPRESSION
                       "\\[  SKIPPED \\]" DISCOVERY_TIMEOUT 60)
endfunction()

# Counting allocation functions: for the binaries that prove a path allocates nothing, and the
# tracer preloaded into the assembled daemon.
add_subdirectory(support)

add_subdirectory(algo)
add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(app)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
if(SYCLOP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The committed .clang-format is the tree's style; this fails on any file that drifts from it.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${CLANG_FORMAT}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_format.cmake)
  set_tests_properties(format PROPERTIES LABELS "unit;style")
endif()
