# Integer Hausdorff kernels: every instruction set against a double-precision reference.
syclop_add_test(test_hausdorff SOURCES test_hausdorff.cpp LIBS syclop::algo)
