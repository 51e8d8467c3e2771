# syclopd: the loop under faults, its outputs, its allocations, and the Table 4 replay. Each
# binary is one ctest test named as the issue names them.
add_library(syclopd_test_fakes STATIC loop_fakes.cpp)
target_link_libraries(syclopd_test_fakes PUBLIC syclop::syclopd_core GTest::gtest)

function(syclopd_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "unit;syclopd" TIMEOUT 120)
endfunction()

find_package(nlohmann_json REQUIRED)
syclopd_test(syclopd_faults SOURCES test_faults.cpp
             LIBS syclopd_test_fakes nlohmann_json::nlohmann_json)
# systemd's watchdog: the longest gap between two kicks, on a manual clock.
syclopd_test(syclopd_watchdog SOURCES test_watchdog.cpp LIBS syclopd_test_fakes)
syclopd_test(syclopd_outputs SOURCES test_outputs.cpp
             LIBS syclopd_test_fakes nlohmann_json::nlohmann_json)
# Sanitizers bring their own allocator, which replacing malloc would bypass: under them the test
# is listed but not built or run (the release build runs it).
if(NOT SYCLOP_SANITIZE)
  syclopd_test(syclopd_no_alloc SOURCES test_no_alloc.cpp LIBS syclopd_test_fakes syclop_alloc_counter)
else()
  add_test(NAME syclopd_no_alloc COMMAND ${CMAKE_COMMAND} -E false)
  set_tests_properties(syclopd_no_alloc PROPERTIES DISABLED TRUE LABELS "unit;syclopd")
endif()

syclopd_test(syclopd_replay SOURCES test_replay.cpp ../../hal/can/dbc_reader.cpp
             LIBS syclopd_test_fakes nlohmann_json::nlohmann_json)
target_compile_definitions(
  syclopd_replay PRIVATE SYCLOPD="$<TARGET_FILE:syclopd>"
                         SYCLOP_OFFICE_MAP="${CMAKE_BINARY_DIR}/tests/app/maps/office-floor")
add_dependencies(syclopd_replay syclopd syclop_office_map)
set_tests_properties(syclopd_replay PROPERTIES LABELS "integration;syclopd")

# The assembled daemon's memory over a 10 000-frame replay, counted by the allocation tracer
# preloaded into it; like syclopd_no_alloc, listed but not built under the sanitizers.
if(NOT SYCLOP_SANITIZE)
  syclopd_test(syclopd_memory SOURCES test_memory.cpp LIBS syclopd_test_fakes)
  target_compile_definitions(syclopd_memory PRIVATE SYCLOPD="$<TARGET_FILE:syclopd>"
                                                    SYCLOP_ALLOC_TRACE="$<TARGET_FILE:syclop_alloc_trace>")
  add_dependencies(syclopd_memory syclopd syclop_alloc_trace)
  set_tests_properties(syclopd_memory PROPERTIES LABELS "integration;syclopd" TIMEOUT 120)
else()
  add_test(NAME syclopd_memory COMMAND ${CMAKE_COMMAND} -E false)
  set_tests_properties(syclopd_memory PROPERTIES DISABLED TRUE LABELS "integration;syclopd")
endif()

# The histogram and the shipped configuration files (a GoogleTest binary like the others).
syclop_add_test(test_syclopd_parts SOURCES test_syclopd_parts.cpp LIBS syclop::syclopd_core)
# The exposure controller against a fake camera whose brightness follows the controls.
syclop_add_test(test_exposure_controller SOURCES test_exposure_controller.cpp
                LIBS syclop::syclopd_core)
