// Real-time set-up of the process after all allocation: locked memory, SCHED_FIFO, CPU affinity.
#pragma once

#include <vector>

#include "syclop/algo/core/result.hpp"

namespace syclop {

struct RealtimeOptions {
  bool lockMemory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop
  int priority = 0;        // SCHED_FIFO 1..99; 0 leaves normal scheduling
  std::vector<int> cpus;   // CPUs the process may run on; empty: all
};

// Applies the options; the error names the configuration key and the limit to raise
// (LimitMEMLOCK, LimitRTPRIO / CPUSchedulingPolicy in the unit).
Status applyRealtime(const RealtimeOptions& options);

}  // namespace syclop
