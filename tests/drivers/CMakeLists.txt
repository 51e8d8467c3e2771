# The drivers' code that needs no device: the pixel formats' layouts and luma conversion.
syclop_add_test(test_drivers SOURCES test_pixel_format.cpp LIBS syclop::drivers)
