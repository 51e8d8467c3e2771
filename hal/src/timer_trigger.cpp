// Timer trigger: edges at start + k * period, with the edges the loop was too slow for counted.
#include "syclop/hal/timer_trigger.hpp"

#include <algorithm>

namespace syclop {

TimerTrigger::TimerTrigger(Clock& clock, MonoNs periodNs)
    : clock_(clock),
      periodNs_(periodNs > 0 ? periodNs : kNsPerSecond),
      next_(clock.now() + periodNs_) {}

TriggerStatus TimerTrigger::wait(MonoNs deadline, TriggerEvent* event) {
  MonoNs now = clock_.now();
  if (next_ > now) {
    clock_.sleepUntil(std::min(next_, deadline));
    if (clock_.now() < next_) return TriggerStatus::kTimeout;
    now = clock_.now();
  }
  // Every edge up to now has happened; the newest wins, the others were missed.
  const MonoNs behind = (now - next_) / periodNs_;
  const MonoNs edge = next_ + behind * periodNs_;
  event->timeNs = edge;
  event->missed = std::uint32_t(behind);
  counters_.edges += std::uint64_t(behind) + 1;
  counters_.missed += std::uint64_t(behind);
  event->seq = counters_.edges;
  next_ = edge + periodNs_;
  return TriggerStatus::kEdge;
}

}  // namespace syclop
