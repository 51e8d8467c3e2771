// A trigger from a clock at a fixed period: the host's stand-in for a GPIO trigger line.
#pragma once

#include "syclop/hal/trigger.hpp"

namespace syclop {

// Edges from a clock at a fixed period (host: replay and demos; a robot without a trigger line
// that still wants a fixed rate below the camera's). The first edge is one period after create.
class TimerTrigger final : public Trigger {
 public:
  TimerTrigger(Clock& clock, MonoNs periodNs);

  TriggerStatus wait(MonoNs deadline, TriggerEvent* event) override;
  TriggerCounters counters() const override { return counters_; }
  const char* lastError() const override { return ""; }

 private:
  Clock& clock_;
  MonoNs periodNs_;
  MonoNs next_;
  TriggerCounters counters_;
};

}  // namespace syclop
