# Counting allocation functions, linked into the test binaries that prove a path allocates
# nothing.
add_library(syclop_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(syclop_alloc_counter PUBLIC .)
