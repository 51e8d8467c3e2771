// Counting replacements of the global allocation functions, linked into the test binaries that
// prove a code path allocates nothing, and preloaded into syclopd as libsyclop_alloc_trace.so
// (alloc_trace.cpp); see alloc_counter.hpp.
#include "alloc_counter.hpp"

#include <pthread.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

namespace {

struct Counters {
  std::atomic<long> news{0};
  std::atomic<long> mallocs{0};
};
Counters gAll;
Counters gWatched;  // the calls of the thread that called watchThisThread()
std::atomic<bool> gWatching{false};
std::atomic<pthread_t> gWatchedThread{};

// pthread_self() reads the thread pointer: no call into the allocator, safe inside malloc.
void count(std::atomic<long> Counters::*kind) {
  (gAll.*kind).fetch_add(1, std::memory_order_relaxed);
  if (gWatching.load(std::memory_order_relaxed) &&
      pthread_equal(pthread_self(), gWatchedThread.load(std::memory_order_relaxed)))
    (gWatched.*kind).fetch_add(1, std::memory_order_relaxed);
}

void* countedNew(std::size_t size) {
  count(&Counters::news);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* countedAlignedNew(std::size_t size, std::align_val_t align) {
  count(&Counters::news);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}

}  // namespace

// Every replaceable form of operator new and delete ([new.delete]).
void* operator new(std::size_t size) {
  return countedNew(size);
}
void* operator new[](std::size_t size) {
  return countedNew(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return countedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return countedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t align) {
  return countedAlignedNew(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return countedAlignedNew(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

// Eigen's own heap path (aligned_malloc) calls malloc, not operator new, so on glibc the C
// allocator is counted too, forwarding to glibc's internal entry points. Sanitizers bring their
// own allocator, so there only operator new is counted.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  count(&Counters::mallocs);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count(&Counters::mallocs);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count(&Counters::mallocs);
  return __libc_realloc(p, size);
}
// glibc's reallocarray is __libc_realloc after this overflow check (its __libc_reallocarray is
// private).
void* reallocarray(void* p, std::size_t n, std::size_t size) {
  count(&Counters::mallocs);
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(n, size, &bytes)) {
    errno = ENOMEM;
    return nullptr;
  }
  return __libc_realloc(p, bytes);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  count(&Counters::mallocs);
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  count(&Counters::mallocs);
  *out = __libc_memalign(align, size);
  return *out != nullptr ? 0 : ENOMEM;
}
// The obsolete ones (malloc.h): old code and libraries still call them.
void* memalign(std::size_t align, std::size_t size) {
  count(&Counters::mallocs);
  return __libc_memalign(align, size);
}
void* valloc(std::size_t size) {
  count(&Counters::mallocs);
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  count(&Counters::mallocs);
  return __libc_pvalloc(size);
}
void free(void* p) {
  __libc_free(p);
}
}
#endif

namespace syclop::test {

AllocCounts allocationCounts() {
  return {gAll.news.load(), gAll.mallocs.load()};
}

void watchThisThread() {
  gWatching.store(false);
  gWatched.news.store(0);
  gWatched.mallocs.store(0);
  gWatchedThread.store(pthread_self());
  gWatching.store(true);
}

AllocCounts watchedThreadCounts() {
  return {gWatched.news.load(), gWatched.mallocs.load()};
}

}  // namespace syclop::test
