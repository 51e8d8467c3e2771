# X-corner extraction on synthetic frames (accuracy, rejection, photometric invariance) and on
# the recorded frames degraded as a dim camera would take them.
add_library(syclop_synthetic_frames STATIC synthetic_frames.cpp)
target_link_libraries(syclop_synthetic_frames PUBLIC syclop::algo GTest::gtest)
syclop_add_test(test_extraction SOURCES test_extractor.cpp test_photometric.cpp
                LIBS syclop_synthetic_frames)
syclop_add_test(test_extraction_dim_frames SOURCES test_dim_frames.cpp
                LIBS syclop_localizer_fixture)
