// syclopd assembled from its configuration: the only place that picks drivers. Everything the
// loop needs is created (and allocated) here, before the loop's first step.
#pragma once

#include <memory>
#include <string>

#include "daemon_config.hpp"
#include "pose_loop.hpp"
#include "pose_outputs.hpp"
#include "syclop/drivers/udp_output.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/clock.hpp"

namespace syclop {

struct DaemonOptions {
  std::string canLog;      // non-empty: the bus to this candump log instead of can.sink
  bool checkOnly = false;  // --check: build and check every part, write nothing, build no loop
};

class Daemon {
 public:
  // With options.checkOnly a candump log is checked (CandumpSink::checkTarget), not created or
  // truncated: a check only checks.
  static Result<std::unique_ptr<Daemon>> create(const DaemonConfig& config,
                                                const DaemonOptions& options, Log& log);

  // Not in check mode.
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
  std::unique_ptr<CanSink> canSink_;
  std::unique_ptr<CanOutput> canOutput_;
  std::unique_ptr<UdpOutput> udpOutput_;  // null without [output.udp]
  PoseOutputs outputs_;
  std::unique_ptr<Watchdog> watchdog_;
  std::unique_ptr<PoseLoop> loop_;
};

// The loop's options from the configuration's [loop], [tracking] and [trigger] keys.
LoopOptions loopOptions(const DaemonConfig& config);

}  // namespace syclop
