// The checkpoint hook of libsyclop_alloc_trace.so, the allocation tracer preloaded into the
// assembled syclopd (LD_PRELOAD; the counting functions are alloc_counter.cpp's). syclopd looks
// the hook up at start-up and calls it when its loop starts ("loop-start") and ends ("loop-end");
// in between, the calls of the loop's thread are counted apart from the other threads', and each
// report of the loop while it runs ("report", on SIGUSR1) prints the loop thread's count so far.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "alloc_counter.hpp"

namespace {

syclop::test::AllocCounts gAllAtStart;
std::uint64_t gStepsAtStart = 0;
bool gLoopRunning = false;  // between "loop-start" and "loop-end"

long allocations(const syclop::test::AllocCounts& c) {
  // On glibc every operator new goes through the counted malloc: mallocs are all of them.
  return syclop::test::kMallocCounted ? c.mallocs : c.news;
}

}  // namespace

// `steps`: the loop's steps so far. At "loop-end", one line on stderr (the loop thread's count is
// what a test judges; the other threads' is for information).
extern "C" __attribute__((visibility("default"))) void syclop_alloc_checkpoint(
    const char* name, std::uint64_t steps) {
  using syclop::test::AllocCounts;
  if (std::strcmp(name, "loop-start") == 0) {
    gStepsAtStart = steps;
    gAllAtStart = syclop::test::allocationCounts();
    syclop::test::watchThisThread();
    gLoopRunning = true;
    return;
  }
  const AllocCounts loop = syclop::test::watchedThreadCounts();
  if (std::strcmp(name, "report") == 0) {  // the loop thread's count so far (SIGUSR1's report)
    if (!gLoopRunning) return;
    std::fprintf(stderr,
                 "syclop_alloc_trace: loop thread: %ld allocations over %" PRIu64 " steps so far\n",
                 allocations(loop), steps - gStepsAtStart);
    return;
  }
  if (std::strcmp(name, "loop-end") != 0) return;
  gLoopRunning = false;
  const AllocCounts all = syclop::test::allocationCounts();
  const AllocCounts others = {all.news - gAllAtStart.news - loop.news,
                              all.mallocs - gAllAtStart.mallocs - loop.mallocs};
  std::fprintf(stderr,
               "syclop_alloc_trace: loop thread: %ld allocations over %" PRIu64
               " steps (news %ld, mallocs %ld); other threads: %ld allocations (news %ld, "
               "mallocs %ld); before the loop: %ld allocations\n",
               allocations(loop), steps - gStepsAtStart, loop.news, loop.mallocs,
               allocations(others), others.news, others.mallocs, allocations(gAllAtStart));
}
