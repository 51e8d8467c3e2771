# The localization method end to end on the recorded frames (SPEC §7), and its allocation proof.
add_library(syclop_localizer_fixture STATIC localizer_fixture.cpp)
target_link_libraries(syclop_localizer_fixture PUBLIC syclop::hal GTest::gtest)
target_compile_definitions(syclop_localizer_fixture PUBLIC SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

syclop_add_test(test_localizer SOURCES test_localizer.cpp LIBS syclop_localizer_fixture)
# Properties over hundreds of poses (hidden landmarks and clutter, tilted and raised sensors):
# seconds here, minutes under qemu-user or a sanitizer, so label "frames" (host only).
syclop_add_test(test_localizer_properties SOURCES test_localizer_properties.cpp LABEL frames
                LIBS syclop_localizer_fixture)
# Its own binary: it replaces the global allocation functions to count them.
syclop_add_test(test_localizer_alloc SOURCES test_localizer_allocation.cpp
                LIBS syclop_localizer_fixture syclop_alloc_counter)
# The recorded degraded frames (issue 12): never a confident wrong pose.
syclop_add_test(test_degraded_frames SOURCES test_degraded_frames.cpp LIBS syclop_localizer_fixture)
# Random poses over the whole floor, rendered at test time (a few seconds): label "frames".
syclop_add_test(test_random_floor SOURCES test_random_floor.cpp LABEL frames
                LIBS syclop_localizer_fixture)
# The office floor at random tilted poses, point level (a few seconds; the map is made by the
# tests/app build): label "frames".
syclop_add_test(test_office_floor SOURCES test_office_floor.cpp LABEL frames
                LIBS syclop_localizer_fixture)
target_compile_definitions(test_office_floor
                           PRIVATE SYCLOP_OFFICE_MAP="${CMAKE_BINARY_DIR}/tests/app/maps/office-floor")
add_dependencies(test_office_floor syclop_office_map)
