// mlockall, SCHED_FIFO and affinity, each failure reported against its configuration key.
#include "realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace syclop {

Status applyRealtime(const RealtimeOptions& options) {
  if (!options.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : options.cpus) CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) < 0)
      return Error{"realtime.cpus: sched_setaffinity failed: " + std::string(std::strerror(errno))};
  }
  if (options.priority > 0) {
    sched_param p{};
    p.sched_priority = options.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) < 0)
      return Error{"realtime.priority = " + std::to_string(options.priority) +
                   ": SCHED_FIFO refused (" + std::strerror(errno) +
                   "; raise LimitRTPRIO or run with CAP_SYS_NICE)"};
  }
  if (options.lockMemory && mlockall(MCL_CURRENT | MCL_FUTURE) < 0)
    return Error{"realtime.lock_memory: mlockall failed (" + std::string(std::strerror(errno)) +
                 "; raise LimitMEMLOCK / ulimit -l)"};
  return Ok{};
}

}  // namespace syclop
