// Monotonic time for the firmware loop: one time base for frames, trigger edges and deadlines.
#pragma once

#include <cstdint>

namespace syclop {

// Nanoseconds on CLOCK_MONOTONIC (the clock V4L2, libcamera and libgpiod stamp events with), so
// a capture time and a trigger edge can be compared directly. Never wall-clock time.
using MonoNs = std::int64_t;

inline constexpr MonoNs kNsPerUs = 1000;
inline constexpr MonoNs kNsPerMs = 1000 * kNsPerUs;
inline constexpr MonoNs kNsPerSecond = 1000 * kNsPerMs;

constexpr MonoNs msToNs(double ms) {
  return static_cast<MonoNs>(ms * double(kNsPerMs));
}
constexpr double nsToMs(MonoNs ns) {
  return double(ns) / double(kNsPerMs);
}

class Clock {
 public:
  virtual ~Clock() = default;

  // The current time, ns. Non-decreasing.
  virtual MonoNs now() const = 0;
  // Returns at `deadline` or soon after (at once when it has passed). Signals do not cut it
  // short: a SIGUSR1 report must not turn into a missing frame on the bus; the loop sees a stop
  // request within one wait, and its waits are bounded by the cycle deadline.
  virtual void sleepUntil(MonoNs deadline) = 0;
};

// CLOCK_MONOTONIC through clock_gettime / clock_nanosleep (host and robot alike).
class MonotonicClock final : public Clock {
 public:
  MonoNs now() const override;
  void sleepUntil(MonoNs deadline) override;
};

// A clock the caller moves by hand; sleepUntil() jumps to the deadline. For tests of timing
// logic that must not depend on the machine's speed.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(MonoNs start = 0) : now_(start) {}
  MonoNs now() const override { return now_; }
  void sleepUntil(MonoNs deadline) override {
    if (deadline > now_) now_ = deadline;
  }
  void advance(MonoNs ns) { now_ += ns; }

 private:
  MonoNs now_;
};

}  // namespace syclop
