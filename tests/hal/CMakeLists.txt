syclop_add_test(test_hal SOURCES test_sensor_file.cpp test_text_parse.cpp LIBS syclop::hal)
