# Calibration (paper §3, SPEC §6): edges, radial lines, conics, corners and the solve on
# synthetic data (unit); the detector and the issue's accuracy targets on rendered images, the
# CLI, and localization with the calibrated sensor. Those render frames (a few seconds each) and,
# like the recorded-frame test, stay out of the sanitizer and emulator runs (label "frames").
add_library(syclop_calib_fixture STATIC calib_fixture.cpp)
target_link_libraries(syclop_calib_fixture PUBLIC syclop::hal GTest::gtest)
target_compile_definitions(syclop_calib_fixture PUBLIC SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

syclop_add_test(test_calibration
  SOURCES test_deriche_edges.cpp test_conic.cpp test_radial_lines.cpp test_calibrator.cpp
  LIBS syclop_calib_fixture)

syclop_add_test(test_calibration_images
  SOURCES test_pattern_detector.cpp test_calibration_accuracy.cpp
  LABEL frames LIBS syclop_calib_fixture)

find_package(nlohmann_json REQUIRED)
syclop_add_test(test_cli_calibrate SOURCES test_cli_calibrate.cpp LABEL cli
  LIBS syclop_calib_fixture nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_calibrate PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_calibrate syclop)

# The last check of the calibration issue: Table 4 localized with the calibrated sensor.
syclop_add_test(test_calibrated_localization SOURCES test_calibrated_localization.cpp
  LABEL frames LIBS syclop_calib_fixture)
