# Fuzz targets, one per parser and decoder (tests/fuzz/README.md). With clang and
# SYCLOP_BUILD_FUZZ=ON (the `fuzz` preset) each becomes a libFuzzer binary, run as
#   mkdir -p /tmp/fz && build/fuzz/tests/fuzz/fuzz_candump -max_total_time=60 /tmp/fz \
#       tests/fuzz/corpus/candump
# (libFuzzer writes new inputs into the first folder, so keep the committed seeds second). With
# any compiler a replay driver runs the same entry point over the seeds and 10,000 generated
# inputs as an ordinary test, so the targets are exercised in every test run.
option(SYCLOP_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
find_package(tomlplusplus REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)

set(SYCLOP_FUZZ_TARGETS
    candump
    can_decode
    floorplan
    sensor
    map_obj
    landmarks
    image
    base
    pattern
    camera
    truth
    daemon_config)

# The code under test, compiled once with coverage counters and the sanitizers and linked into
# every libFuzzer binary: the parsers of hal and the daemon's configuration, and the BVH, which
# fuzz_map_obj builds over every accepted scene (a bad vertex once made that build write out of
# bounds).
set(formats ${PROJECT_SOURCE_DIR}/hal/formats/src)
set(can ${PROJECT_SOURCE_DIR}/hal/can/src)
set(SYCLOP_FUZZ_CODE
    ${formats}/atomic_file.cpp
    ${formats}/base_file.cpp
    ${formats}/camera_file.cpp
    ${can}/group_assembler.cpp
    ${can}/protocol.cpp
    ${can}/candump_log.cpp
    ${formats}/floorplan_file.cpp
    ${formats}/image_io.cpp
    ${formats}/map_file.cpp
    ${formats}/pattern_file.cpp
    ${formats}/sensor_file.cpp
    ${formats}/text_file.cpp
    ${formats}/text_parse.cpp
    ${formats}/toml_text.cpp
    ${formats}/truth_file.cpp
    ${PROJECT_SOURCE_DIR}/app/syclopd/daemon_config.cpp
    ${PROJECT_SOURCE_DIR}/drivers/src/ip_address.cpp
    ${PROJECT_SOURCE_DIR}/algo/simulator/src/bvh.cpp)

if(SYCLOP_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SYCLOP_BUILD_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  add_library(syclop_fuzz_code OBJECT ${SYCLOP_FUZZ_CODE})
  # algo for the types and validations the parsers use; its code carries no counters.
  target_include_directories(
    syclop_fuzz_code PUBLIC ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/hal/formats/include
                            ${PROJECT_SOURCE_DIR}/hal/can/include ${PROJECT_SOURCE_DIR}/app/syclopd
                            ${PROJECT_SOURCE_DIR}/drivers/include)
  target_link_libraries(
    syclop_fuzz_code PUBLIC syclop::algo tomlplusplus::tomlplusplus tinyobjloader::tinyobjloader
                            PNG::PNG ZLIB::ZLIB)
  target_compile_options(syclop_fuzz_code PUBLIC -fsanitize=fuzzer-no-link,address,undefined)
endif()

foreach(target ${SYCLOP_FUZZ_TARGETS})
  add_executable(fuzz_replay_${target} fuzz_${target}.cpp replay_main.cpp)
  if(target STREQUAL "daemon_config")
    target_link_libraries(fuzz_replay_${target} PRIVATE syclop::syclopd_core)
  else()
    target_link_libraries(fuzz_replay_${target} PRIVATE syclop::hal ZLIB::ZLIB)
  endif()
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(fuzz_replay_${target} PROPERTIES LABELS "unit;fuzz")

  if(SYCLOP_BUILD_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE syclop_fuzz_code)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    list(APPEND SYCLOP_FUZZ_BINARIES fuzz_${target})
  endif()
endforeach()

if(SYCLOP_BUILD_FUZZ)
  # `cmake --build --preset fuzz --target fuzz_all` builds every libFuzzer binary and nothing
  # else (the test command's fuzz step).
  add_custom_target(fuzz_all DEPENDS ${SYCLOP_FUZZ_BINARIES})
endif()
