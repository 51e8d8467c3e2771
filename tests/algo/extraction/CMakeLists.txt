# X-corner extraction on synthetic frames (accuracy, rejection).
add_library(syclop_synthetic_frames STATIC synthetic_frames.cpp)
target_link_libraries(syclop_synthetic_frames PUBLIC syclop::algo GTest::gtest)
syclop_add_test(test_extraction SOURCES test_extractor.cpp LIBS syclop_synthetic_frames)
