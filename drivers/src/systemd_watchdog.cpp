// sd_notify wrapper: the loop's liveness and status go to systemd (Type=notify, WatchdogSec=).
#include "syclop/drivers/systemd_watchdog.hpp"

#include <systemd/sd-daemon.h>

#include <cstdio>

namespace syclop {

std::unique_ptr<SystemdWatchdog> SystemdWatchdog::create() {
  std::uint64_t usec = 0;
  // 0 = do not unset the environment: a child (none today) could still notify.
  const MonoNs interval = sd_watchdog_enabled(0, &usec) > 0 ? MonoNs(usec) * kNsPerUs : 0;
  return std::unique_ptr<SystemdWatchdog>(new SystemdWatchdog(interval));
}

void SystemdWatchdog::ready() {
  sd_notify(0, "READY=1");
}

void SystemdWatchdog::kick() {
  sd_notify(0, "WATCHDOG=1");
}

void SystemdWatchdog::status(const char* line) {
  char msg[320];
  std::snprintf(msg, sizeof msg, "STATUS=%s", line);
  sd_notify(0, msg);
}

void SystemdWatchdog::stopping() {
  sd_notify(0, "STOPPING=1");
}

}  // namespace syclop
