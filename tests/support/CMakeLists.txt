# Counting allocation functions, built twice from the same object: linked into the test binaries
# that prove a path allocates nothing (syclop_alloc_counter), and as the tracer preloaded into the
# assembled syclopd (build/<preset>/tests/support/libsyclop_alloc_trace.so, README "Firmware").
add_library(syclop_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(syclop_alloc_counter PUBLIC .)
set_target_properties(syclop_alloc_counter PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Sanitizers bring their own allocator and must be loaded first: no tracer there.
if(NOT SYCLOP_SANITIZE)
  add_library(syclop_alloc_trace SHARED alloc_trace.cpp $<TARGET_OBJECTS:syclop_alloc_counter>)
  target_include_directories(syclop_alloc_trace PRIVATE .)
  target_link_libraries(syclop_alloc_trace PRIVATE Threads::Threads)
endif()
