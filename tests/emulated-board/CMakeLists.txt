# The emulated arm64 board: probe programs for the kernel interfaces syclopd uses (V4L2, the GPIO
# character device, SocketCAN), vivid_feed (plays recorded frames into vivid for syclopd), and
# the ctest tests (label "board"): the .deb, and the boots of the board under
# qemu-system-aarch64 (tests/emulated-board/run.sh runs the same on its own). Paths are
# spelled out so the file reads the same whether added as a subdirectory or included.
if(NOT SYCLOP_BUILD_TESTS)
  return()
endif()

set(syclop_board_bin ${PROJECT_BINARY_DIR}/tests/emulated-board)
# uvc_feed answers a configfs UVC gadget; usbip_camera serves a UVC camera over USB/IP (the
# README's "A USB camera for libcamera" says why both exist and what each gave).
# notify_probe plays systemd's side of sd_notify for the fault stage's watchdog.
foreach(probe v4l2_loopback_probe gpio_edge_probe can_probe vivid_feed uvc_feed usbip_camera
              notify_probe)
  add_executable(${probe} ${CMAKE_CURRENT_LIST_DIR}/probes/${probe}.cpp)
  set_target_properties(${probe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${syclop_board_bin})
endforeach()
target_link_libraries(can_probe PRIVATE syclop::hal)
target_link_libraries(vivid_feed PRIVATE syclop::hal)
# What libcamera's camera manager makes of the board's cameras; only where a libcamera for the
# target is found (toolchain/packages-cross-libcamera-dev.txt unpacks Debian's arm64 -dev files).
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(SYCLOP_BOARD_LIBCAMERA QUIET IMPORTED_TARGET libcamera>=0.3)
endif()
if(SYCLOP_BOARD_LIBCAMERA_FOUND)
  add_executable(libcamera_probe ${CMAKE_CURRENT_LIST_DIR}/probes/libcamera_probe.cpp)
  set_target_properties(libcamera_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${syclop_board_bin})
  target_link_libraries(libcamera_probe PRIVATE PkgConfig::SYCLOP_BOARD_LIBCAMERA)
endif()

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  # The Debian package (board/CMakeLists.txt), made by cpack as a test fixture so that the board
  # test installs the very package a robot gets; the test checks what the package holds and says.
  add_test(NAME package_deb
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/check-package.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_VERSION})
  set_tests_properties(package_deb PROPERTIES LABELS board TIMEOUT 300 FIXTURES_SETUP syclop_deb)
  add_test(NAME emulated_board_probes
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/run.sh probes
                   --programs ${syclop_board_bin}
                   --work ${syclop_board_bin}/probes-run)
  # The script bounds each of its steps; this is the backstop if it hangs itself.
  set_tests_properties(emulated_board_probes PROPERTIES LABELS board TIMEOUT 420 RUN_SERIAL ON)
  # A stage that boots syclopd from the package (run.sh STAGE), after package_deb made it.
  function(syclop_package_stage name stage timeout)
    add_test(NAME ${name}
             COMMAND ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/run.sh ${stage}
                     --programs ${syclop_board_bin}
                     --package ${PROJECT_BINARY_DIR}/syclop_${PROJECT_VERSION}_arm64.deb
                     --work ${syclop_board_bin}/${stage}-run)
    set_tests_properties(${name} PROPERTIES LABELS board TIMEOUT ${timeout} RUN_SERIAL ON
                         FIXTURES_REQUIRED syclop_deb)
  endfunction()
  # syclopd from the package on vivid, PL061 and vcan0, one trigger per Table 4 frame.
  syclop_package_stage(emulated_board firmware 600)
  # The office floor's image base for stage "office", made by the arm64 syclop under the
  # cross build's emulator from the map tests/app generates, as the package's base is
  # (board/CMakeLists.txt): what a technician flashes with a new map.
  set(syclop_office_map_dir ${PROJECT_BINARY_DIR}/tests/app/maps/office-floor)
  add_custom_command(
    OUTPUT ${syclop_board_bin}/office-floor.base
    COMMAND ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:syclop> base build
            --sensor ${PROJECT_SOURCE_DIR}/board/sensors/syclop-paper.toml
            --map ${syclop_office_map_dir} -o ${syclop_board_bin}/office-floor.base
    DEPENDS syclop ${PROJECT_SOURCE_DIR}/board/sensors/syclop-paper.toml
            ${PROJECT_SOURCE_DIR}/board/maps/generate.py
    COMMENT "Image base of the office floor for stage office"
    VERBATIM)
  add_custom_target(syclop_office_base ALL DEPENDS ${syclop_board_bin}/office-floor.base)
  add_dependencies(syclop_office_base syclop_office_map)
  # The same package on the office floor's drive through two doorways (guest/office.sh), with
  # the allocation tracer.
  syclop_package_stage(emulated_board_office office 720)
  # The same package through bus-off, camera unplug, a stopped feed, corrupt frames and a
  # trigger storm (guest/faults.sh); judged by check_faults.py.
  syclop_package_stage(emulated_board_faults faults 720)
  # The same package with camera.source = "libcamera" on a USB camera (usbredir_camera on the
  # host, QEMU's usb-redir on xHCI), unplugged and plugged back (guest/libcamera.sh).
  syclop_package_stage(emulated_board_libcamera libcamera 720)
endif()
