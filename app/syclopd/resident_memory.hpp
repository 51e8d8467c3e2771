// syclopd's own memory as the kernel counts it, for its log: read without allocating, so the
// loop's latency report (SIGUSR1, and at exit) can include it.
#pragma once

namespace syclop {

struct ResidentMemory {
  long residentKiB = -1;  // VmRSS: the process's pages in RAM now, KiB; -1 when unknown
  long peakKiB = -1;      // VmHWM: the most that was ever resident, KiB; -1 when unknown
};

// VmRSS and VmHWM of /proc/self/status, read into a fixed buffer on the stack.
ResidentMemory readResidentMemory();

}  // namespace syclop
