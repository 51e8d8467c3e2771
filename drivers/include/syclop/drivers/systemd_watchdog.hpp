// systemd's service notification (sd_notify): READY=1, WATCHDOG=1, STATUS=, STOPPING=1.
#pragma once

#include <memory>

#include "syclop/hal/watchdog.hpp"

namespace syclop {

// Reads WatchdogSec from the environment systemd gives the service (sd_watchdog_enabled). Outside
// systemd (no NOTIFY_SOCKET) every call is a cheap no-op.
class SystemdWatchdog final : public Watchdog {
 public:
  static std::unique_ptr<SystemdWatchdog> create();

  void ready() override;
  void kick() override;
  void status(const char* line) override;
  void stopping() override;
  MonoNs intervalNs() const override { return intervalNs_; }

 private:
  SystemdWatchdog(MonoNs intervalNs) : intervalNs_(intervalNs) {}
  MonoNs intervalNs_;
};

}  // namespace syclop
