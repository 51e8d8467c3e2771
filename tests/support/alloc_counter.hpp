// Heap-allocation counters for tests: a binary that links syclop_alloc_counter has every global
// operator new (and, on glibc without sanitizers, malloc and friends) counted.
#pragma once

namespace syclop::test {

struct AllocCounts {
  long news = 0;
  long mallocs = 0;
};

// Calls so far since the program started.
AllocCounts allocationCounts();

// Eigen's heap path calls malloc, not operator new, so malloc is counted too where it can be
// (glibc); sanitizers bring their own allocator, so there only operator new is counted.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
inline constexpr bool kMallocCounted = true;
#else
inline constexpr bool kMallocCounted = false;
#endif

}  // namespace syclop::test
