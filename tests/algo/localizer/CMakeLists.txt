# The localization method end to end on the recorded frames (SPEC §7), and its allocation proof.
add_library(syclop_localizer_fixture STATIC localizer_fixture.cpp)
target_link_libraries(syclop_localizer_fixture PUBLIC syclop::hal GTest::gtest)
target_compile_definitions(syclop_localizer_fixture PUBLIC SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

syclop_add_test(test_localizer SOURCES test_localizer.cpp LIBS syclop_localizer_fixture)
# Its own binary: it replaces the global allocation functions to count them.
syclop_add_test(test_localizer_alloc SOURCES test_localizer_allocation.cpp
                LIBS syclop_localizer_fixture syclop_alloc_counter)
# The recorded degraded frames (issue 12): never a confident wrong pose.
syclop_add_test(test_degraded_frames SOURCES test_degraded_frames.cpp LIBS syclop_localizer_fixture)
# Random poses over the whole floor, rendered at test time (a few seconds): label "frames".
syclop_add_test(test_random_floor SOURCES test_random_floor.cpp LABEL frames
                LIBS syclop_localizer_fixture)
