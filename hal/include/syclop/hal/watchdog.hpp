// The service manager's view of syclopd: ready, alive, status text, stopping (systemd on the
// robot, nothing on the host).
#pragma once

#include "syclop/hal/clock.hpp"

namespace syclop {

// Contract: every call is cheap, never blocks, never allocates and may be made in the loop.
// A watchdog that is not armed (no service manager) ignores kick().
class Watchdog {
 public:
  virtual ~Watchdog() = default;

  virtual void ready() = 0;                   // start-up done: all allocation behind us
  virtual void kick() = 0;                    // the loop is alive
  virtual void status(const char* line) = 0;  // one short line for `systemctl status`
  virtual void stopping() = 0;                // clean stop begun
  // How often kick() must come, ns; 0 when nobody watches. The loop kicks once per step, so its
  // longest step (the cycle deadline, or an edge's frame wait plus localization) must be shorter.
  virtual MonoNs intervalNs() const = 0;
};

// No service manager: counts the calls (tests look at them), remembers the last status.
class NullWatchdog final : public Watchdog {
 public:
  void ready() override { ++readies_; }
  void kick() override { ++kicks_; }
  void status(const char* line) override;
  void stopping() override { ++stoppings_; }
  MonoNs intervalNs() const override { return 0; }

  long readies() const { return readies_; }
  long kicks() const { return kicks_; }
  long stoppings() const { return stoppings_; }
  const char* lastStatus() const { return status_; }

 private:
  long readies_ = 0;
  long kicks_ = 0;
  long stoppings_ = 0;
  char status_[256] = {};
};

}  // namespace syclop
