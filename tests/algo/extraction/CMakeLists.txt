syclop_add_test(test_extraction SOURCES test_extractor.cpp LIBS syclop::algo)
