// The watchdog of a process no service manager watches.
#include "syclop/hal/watchdog.hpp"

#include <cstdio>

namespace syclop {

void NullWatchdog::status(const char* line) {
  std::snprintf(status_, sizeof status_, "%s", line);
}

}  // namespace syclop
