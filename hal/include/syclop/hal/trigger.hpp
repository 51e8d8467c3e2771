// The trigger: when a frame is wanted. Edges on a GPIO line (the drive controller or a strobe),
// a timer on the host, or none at all (free-running: every frame is used).
#pragma once

#include <cstdint>

#include "syclop/hal/clock.hpp"

namespace syclop {

struct TriggerEvent {
  MonoNs timeNs = 0;         // when the edge happened (kernel time stamp), CLOCK_MONOTONIC
  std::uint64_t seq = 0;     // edges seen since start, this one included
  std::uint32_t missed = 0;  // edges that came before this one since the last wait() and were
                             // superseded by it (the loop was busy): each is a frame not taken
};

enum class TriggerStatus : std::uint8_t {
  kEdge,     // `event` holds the newest edge
  kTimeout,  // no edge before the deadline
  kError,    // the line cannot be read; the trigger is resetting itself (logged, counted)
};

struct TriggerCounters {
  std::uint64_t edges = 0;   // edges seen (debounced)
  std::uint64_t missed = 0;  // edges superseded before the loop took them
  std::uint64_t errors = 0;  // failed system calls
  std::uint64_t resets = 0;  // line requests released and made again
};

// Contract: wait() returns at the newest pending edge or at `deadline`, whichever is first,
// never allocates after create(), never throws. The frame used for an edge is the first whose
// capture time stamp is after the edge's time stamp (the loop's rule, not the trigger's).
class Trigger {
 public:
  virtual ~Trigger() = default;

  virtual TriggerStatus wait(MonoNs deadline, TriggerEvent* event) = 0;
  virtual TriggerCounters counters() const = 0;
  virtual const char* lastError() const = 0;
};

}  // namespace syclop
