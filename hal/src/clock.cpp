// CLOCK_MONOTONIC for the loop: the clock drivers stamp frames and edges with.
#include "syclop/hal/clock.hpp"

#include <cerrno>
#include <ctime>

namespace syclop {

MonoNs MonotonicClock::now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return MonoNs(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

void MonotonicClock::sleepUntil(MonoNs deadline) {
  if (deadline <= now()) return;
  timespec ts{};
  ts.tv_sec = time_t(deadline / kNsPerSecond);
  ts.tv_nsec = long(deadline % kNsPerSecond);
  // Absolute, so resuming after a signal does not stretch the sleep.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace syclop
