# The emulated arm64 board: probe programs for the kernel interfaces syclopd uses (V4L2, the GPIO
# character device, SocketCAN), and the ctest tests that boot the board under qemu-system-aarch64
# and run them (label "board"; tests/emulated-board/run.sh runs the same on its own). Paths are
# spelled out so the file reads the same whether added as a subdirectory or included.
if(NOT SYCLOP_BUILD_TESTS)
  return()
endif()

set(syclop_board_bin ${PROJECT_BINARY_DIR}/tests/emulated-board)
foreach(probe v4l2_loopback_probe gpio_edge_probe can_probe)
  add_executable(${probe} ${CMAKE_CURRENT_LIST_DIR}/probes/${probe}.cpp)
  set_target_properties(${probe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${syclop_board_bin})
endforeach()
target_link_libraries(can_probe PRIVATE syclop::hal)

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  add_test(NAME emulated_board_probes
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/run.sh probes
                   --programs ${syclop_board_bin}
                   --work ${syclop_board_bin}/probes-run)
  # The script bounds each of its steps; this is the backstop if it hangs itself.
  set_tests_properties(emulated_board_probes PROPERTIES LABELS board TIMEOUT 420 RUN_SERIAL ON)
endif()
