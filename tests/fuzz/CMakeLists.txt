# Fuzz targets. With clang and SYCLOP_BUILD_FUZZ=ON each becomes a libFuzzer binary, run as
#   mkdir -p /tmp/fz && fuzz_candump -max_total_time=60 /tmp/fz tests/fuzz/corpus/candump
# (libFuzzer writes new inputs into the first folder, so keep the committed seeds second). With
# any compiler a replay driver runs the same entry point over the seeds and 10,000 generated
# inputs as an ordinary test, so the targets are exercised in every test run.
option(SYCLOP_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

set(SYCLOP_FUZZ_TARGETS candump can_decode floorplan)
# The code under test is compiled into each libFuzzer binary so it carries coverage counters.
set(SYCLOP_FUZZ_CAN_SOURCES ${PROJECT_SOURCE_DIR}/hal/can/src/protocol.cpp
                            ${PROJECT_SOURCE_DIR}/hal/can/src/group_assembler.cpp
                            ${PROJECT_SOURCE_DIR}/hal/can/src/candump_log.cpp
                            ${PROJECT_SOURCE_DIR}/hal/formats/src/text_file.cpp
                            ${PROJECT_SOURCE_DIR}/hal/formats/src/text_parse.cpp)
set(SYCLOP_FUZZ_SOURCES_candump ${SYCLOP_FUZZ_CAN_SOURCES})
set(SYCLOP_FUZZ_SOURCES_can_decode ${SYCLOP_FUZZ_CAN_SOURCES})
set(SYCLOP_FUZZ_SOURCES_floorplan ${PROJECT_SOURCE_DIR}/hal/formats/src/floorplan_file.cpp
                                  ${PROJECT_SOURCE_DIR}/hal/formats/src/text_file.cpp
                                  ${PROJECT_SOURCE_DIR}/hal/formats/src/text_parse.cpp)

foreach(target ${SYCLOP_FUZZ_TARGETS})
  add_executable(fuzz_replay_${target} fuzz_${target}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE syclop::hal)
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(fuzz_replay_${target} PROPERTIES LABELS "unit;fuzz")

  if(SYCLOP_BUILD_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "SYCLOP_BUILD_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
    endif()
    add_executable(fuzz_${target} fuzz_${target}.cpp ${SYCLOP_FUZZ_SOURCES_${target}})
    # algo for its headers (the map and scene types, Eigen); its code carries no counters.
    target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/hal/include
                               ${PROJECT_SOURCE_DIR}/hal/formats/include ${PROJECT_SOURCE_DIR}/hal/can/include)
    target_link_libraries(fuzz_${target} PRIVATE syclop::algo)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  endif()
endforeach()
