// A GPIO trigger line through libgpiod v2 (>= 2.1): chip + offset or line name, edge choice,
// kernel debounce, CLOCK_MONOTONIC kernel time stamps.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/trigger.hpp"

namespace syclop {

struct GpiodOptions {
  std::string chip;  // "/dev/gpiochip0" or "gpiochip0"; "" to find `line` on any chip
  int offset = -1;   // line offset on the chip; -1 to use `line`
  std::string line;  // line name (device tree gpio-line-names)
  enum class Edge : std::uint8_t { kRising, kFalling, kBoth } edge = Edge::kRising;
  int debounceUs = 0;  // kernel debounce period, microseconds; 0: none
  MonoNs backoffMinNs = msToNs(200);
  MonoNs backoffMaxNs = msToNs(5000);
};

class GpiodTrigger final : public Trigger {
 public:
  // The line must exist and be requestable (an error naming chip and line otherwise).
  static Result<std::unique_ptr<GpiodTrigger>> create(const GpiodOptions& options, Log& log,
                                                      Clock& clock);
  ~GpiodTrigger() override;

  TriggerStatus wait(MonoNs deadline, TriggerEvent* event) override;
  TriggerCounters counters() const override;
  const char* lastError() const override;

  struct Impl;

 private:
  explicit GpiodTrigger(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace syclop
