syclop_add_test(test_cli SOURCES test_cli_model.cpp LABEL cli LIBS syclop::hal)
target_compile_definitions(test_cli PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli syclop)
# `syclop targets`: reads the PDF back (zlib for its content streams) and asks pdfinfo.
find_package(ZLIB REQUIRED)
syclop_add_test(test_cli_targets SOURCES test_cli_targets.cpp pdf_pages.cpp LABEL cli
                LIBS ZLIB::ZLIB)
target_compile_definitions(test_cli_targets PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_targets syclop)
add_subdirectory(syclopd)

# `syclop-decode` on crafted logs (good, swapped, lost, corrupt, unreadable): exit codes and rows.
find_package(nlohmann_json REQUIRED)
syclop_add_test(test_cli_decode SOURCES test_cli_decode.cpp LABEL cli
                LIBS syclop::hal nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_decode PRIVATE SYCLOP_DECODE="$<TARGET_FILE:syclop_decode>")
add_dependencies(test_cli_decode syclop_decode)

# The map tools (survey, check) on the recorded frames: seconds, not a unit test.
syclop_add_test(test_cli_map SOURCES test_cli_map.cpp LABEL cli
                LIBS syclop::hal nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_map PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_map syclop)

# `syclop map coverage` on the office floor, a split room and the tape-room (a few seconds).
# The office floor (6 MB of OBJ) is made here by board/maps/generate.py, not committed.
find_program(SYCLOP_PYTHON3 python3 REQUIRED)
set(syclop_office ${CMAKE_CURRENT_BINARY_DIR}/maps/office-floor)
add_custom_command(
  OUTPUT ${syclop_office}/scene.obj ${syclop_office}/scene.mtl ${syclop_office}/landmarks.csv
  COMMAND ${SYCLOP_PYTHON3} -B ${PROJECT_SOURCE_DIR}/board/maps/generate.py
          ${CMAKE_CURRENT_BINARY_DIR}/maps office-floor
  DEPENDS ${PROJECT_SOURCE_DIR}/board/maps/generate.py
  COMMENT "Generating the office-floor map")
add_custom_target(syclop_office_map DEPENDS ${syclop_office}/scene.obj)
syclop_add_test(test_cli_coverage SOURCES test_cli_coverage.cpp LABEL cli
                LIBS syclop::hal syclop::algo nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_coverage PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>"
                                                     SYCLOP_OFFICE_MAP="${syclop_office}")
add_dependencies(test_cli_coverage syclop syclop_office_map)

# The README's walkthrough end to end on the tape-room (renders 30 frames: about a minute).
syclop_add_test(test_walkthrough SOURCES test_walkthrough.cpp LABEL cli LIBS syclop::hal)
target_compile_definitions(test_walkthrough PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_walkthrough syclop)

# `syclop experiment robustness` on four frames (seconds); the full sweep is an experiment.
find_package(nlohmann_json REQUIRED)
syclop_add_test(test_cli_robustness SOURCES test_cli_robustness.cpp LABEL cli
                LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_robustness PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_robustness syclop)

# What the programs accept: numbers out of range, outputs onto devices, folders, FIFOs, planted
# links and a full disk (a tmpfs in a private namespace); about a second.
syclop_add_test(test_cli_policy SOURCES test_cli_policy.cpp LABEL cli)
target_compile_definitions(test_cli_policy PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_policy syclop)

# Strict JSON from `syclop locate`, also for frames with nothing in them (a second or two).
syclop_add_test(test_cli_json SOURCES test_cli_json.cpp LABEL cli
                LIBS syclop::hal nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_json PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_json syclop)

# `syclop experiment office` on the recorded office-floor frames (issue 13; a few seconds).
syclop_add_test(test_cli_office SOURCES test_cli_office.cpp LABEL cli
                LIBS syclop::hal nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_office PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>"
                                                   SYCLOP_OFFICE_MAP="${syclop_office}")
add_dependencies(test_cli_office syclop syclop_office_map)

# A map at the 4096-landmark limit builds and loads; the 4097th is refused (a few seconds).
syclop_add_test(test_cli_large_map SOURCES test_cli_large_map.cpp LABEL cli LIBS syclop::hal)
target_compile_definitions(test_cli_large_map PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_large_map syclop)
