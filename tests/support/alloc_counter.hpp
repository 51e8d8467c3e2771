// Heap-allocation counters for tests: a binary that links syclop_alloc_counter (or runs with
// libsyclop_alloc_trace.so preloaded) has every global operator new (and, on glibc without
// sanitizers, malloc, calloc, realloc, reallocarray, aligned_alloc, posix_memalign, memalign,
// valloc and pvalloc) counted.
#pragma once

namespace syclop::test {

struct AllocCounts {
  long news = 0;
  long mallocs = 0;
};

// Calls so far since the program started.
AllocCounts allocationCounts();

// From now on the calling thread's calls are also counted apart (restarting from zero): what a
// loop's thread allocates while other threads (a camera library's) do their own work.
void watchThisThread();
// The watched thread's calls since watchThisThread(); zeros before it was called.
AllocCounts watchedThreadCounts();

// Eigen's heap path calls malloc, not operator new, so malloc is counted too where it can be
// (glibc); sanitizers bring their own allocator, so there only operator new is counted.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
inline constexpr bool kMallocCounted = true;
#else
inline constexpr bool kMallocCounted = false;
#endif

}  // namespace syclop::test
