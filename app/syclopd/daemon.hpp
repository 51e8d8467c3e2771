// syclopd assembled from its configuration: the only place that picks drivers. Everything the
// loop needs is created (and allocated) here, before the loop's first step.
#pragma once

#include <memory>
#include <string>

#include "daemon_config.hpp"
#include "pose_loop.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/result.hpp"

namespace syclop {

class Daemon {
 public:
  // `canLog` non-empty: write the bus to that candump log instead of can.sink (--can-log).
  static Result<std::unique_ptr<Daemon>> create(const DaemonConfig& config,
                                                const std::string& canLog, Log& log);

  PoseLoop& loop() { return *loop_; }
  Watchdog& watchdog() { return *watchdog_; }
  const DaemonConfig& config() const { return config_; }

 private:
  explicit Daemon(const DaemonConfig& config) : config_(config) {}

  DaemonConfig config_;
  MonotonicClock clock_;
  std::unique_ptr<FrameSource> source_;
  std::unique_ptr<ExposureController> exposure_;
  std::unique_ptr<Trigger> trigger_;
  std::unique_ptr<FrameLocalizer> localizer_;
  std::unique_ptr<PoseSink> sink_;
  std::unique_ptr<Watchdog> watchdog_;
  std::unique_ptr<PoseLoop> loop_;
};

// The loop's options from the configuration's [loop], [tracking], [trigger] and [can] keys.
LoopOptions loopOptions(const DaemonConfig& config);

}  // namespace syclop
