# The simulator's files (maps, images, cameras), the committed maps and recorded frames, and the CLI.
find_package(tomlplusplus REQUIRED)
syclop_add_test(test_hal_sim SOURCES test_map_file.cpp test_image_io.cpp LIBS syclop::hal)
syclop_add_test(test_sim_maps SOURCES sim_fixtures.cpp test_paper_lab.cpp test_calib_box.cpp
  test_camera_file.cpp
  LIBS syclop::hal tomlplusplus::tomlplusplus)
# Floor-plan maps: the format's checks, the scene it builds, its targets rendered, tape-room.
syclop_add_test(test_floorplan SOURCES sim_fixtures.cpp test_floorplan_file.cpp LIBS syclop::hal)
# Re-renders all 41 committed frames (about 15 s of one core in Release): not in the ASan run.
syclop_add_test(test_sim_frames SOURCES sim_fixtures.cpp test_recorded_frames.cpp LABEL frames
  LIBS syclop::hal)
# `syclop render` end to end; it lives here because tests/app takes no subfolders yet.
syclop_add_test(test_cli_render SOURCES test_cli_render.cpp LABEL cli LIBS syclop::hal)
target_compile_definitions(test_cli_render PRIVATE SYCLOP_CLI="$<TARGET_FILE:syclop>")
add_dependencies(test_cli_render syclop)

# The committed maps are the generator's output (the generator needs only Python 3).
find_program(PYTHON3 python3)
if(PYTHON3)
  add_test(NAME maps_generated COMMAND ${CMAKE_COMMAND} -DPYTHON=${PYTHON3}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${CMAKE_CURRENT_BINARY_DIR}
           -P ${CMAKE_CURRENT_SOURCE_DIR}/check_maps.cmake)
  set_tests_properties(maps_generated PROPERTIES LABELS unit)
endif()
