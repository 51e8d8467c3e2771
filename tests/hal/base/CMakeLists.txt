find_package(ZLIB REQUIRED)
syclop_add_test(test_base_file SOURCES test_base_file.cpp LIBS syclop::hal ZLIB::ZLIB)
