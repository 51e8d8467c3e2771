// The firmware loop: trigger -> frame -> localize (tracking, global fallback) -> CAN -> watchdog.
// Built once at start-up from the hal interfaces; step() allocates nothing.
#pragma once

#include <array>
#include <csignal>
#include <cstddef>
#include <cstdint>

#include "exposure_controller.hpp"
#include "latency_histogram.hpp"
#include "syclop/hal/can_protocol.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/frame_localizer.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_sink.hpp"
#include "syclop/hal/trigger.hpp"
#include "syclop/hal/watchdog.hpp"

namespace syclop {

struct LoopTiming {
  // Free-running: a group goes out at least this often; no frame by then -> NoFrame. Triggered:
  // no edge for this long -> NoFrame (a silent trigger line).
  MonoNs cycleDeadlineNs = msToNs(120);
  // Triggered: after an edge, the frame captured after it must arrive within this long, else
  // TriggerTimeout.
  MonoNs triggerFrameTimeoutNs = msToNs(100);
  // A pose older than this (capture -> result) when it is ready goes out as Overrun.
  MonoNs maxLatencyNs = msToNs(200);
  // Until the first frame, a missing frame is Starting rather than NoFrame for this long.
  MonoNs startupGraceNs = msToNs(3000);
  MonoNs statusPeriodNs = msToNs(1000);  // systemd STATUS= line
};

struct LoopOptions {
  LoopTiming timing;
  std::uint32_t baseId = can::kDefaultBaseId;
  bool tracking = true;                   // pass the last good pose as a prior
  MonoNs trackingMaxAgeNs = msToNs(500);  // a prior older than this is not used
};

// The parts the loop borrows; all outlive it. `trigger` null means free-running.
struct LoopParts {
  Clock& clock;
  FrameSource& source;
  Trigger* trigger;
  FrameLocalizer& localizer;
  PoseSink& sink;
  Watchdog& watchdog;
  Log& log;
  ExposureController* exposure = nullptr;  // null: the camera keeps its own exposure
};

// Latency stages kept per group, each in its own histogram.
enum class LoopStage : std::uint8_t {
  kAcquire,  // capture time stamp -> frame in the loop's hands (driver and queue delay)
  kExtract,  // localizer stages, as the localizer reports them
  kMatch,
  kRefine,
  kLocalize,  // the whole localize() call(s), fallback included
  kSend,      // encode + hand to the sink
  kTotal,     // capture time stamp -> group handed to the sink (the Latency signal)
};
inline constexpr int kLoopStages = 7;
const char* loopStageName(LoopStage stage);

struct LoopCounters {
  std::uint64_t steps = 0;
  std::uint64_t groups = 0;  // groups handed to the sink
  std::uint64_t validGroups = 0;
  std::uint64_t framesSeen = 0;   // frames captured since start (FrameSeq), gaps included
  std::uint64_t dropped = 0;      // captured but never turned into a group (DroppedFrames)
  std::uint64_t staleFrames = 0;  // triggered: captured before the edge, skipped by design
  std::uint64_t fallbacks = 0;    // tracking failed, global search tried
  std::uint64_t missedEdges = 0;  // trigger edges superseded while busy
  std::array<std::uint64_t, 16> reasons{};  // groups per Status.Reason
};

class PoseLoop {
 public:
  PoseLoop(const LoopParts& parts, const LoopOptions& options);

  enum class StepResult : std::uint8_t { kContinue, kEnd };
  // One cycle: waits for a frame (or the deadline), localizes, sends exactly one group.
  StepResult step();

  // Steps until *stop is set or a finite source ends, then sends the Stopping group. Logs a
  // latency report whenever *report is set (and clears it). Returns the number of groups sent.
  std::uint64_t run(const volatile std::sig_atomic_t* stop, volatile std::sig_atomic_t* report);

  // The last group, invalid with `reason` (Stopping); tells the watchdog.
  void finish(can::Reason reason = can::Reason::kStopping);

  // Per-stage latency lines into the log (SIGUSR1), and the one-line summary for STATUS=.
  void report();
  void formatStatus(char* out, std::size_t size) const;

  const LoopCounters& counters() const { return counters_; }
  const LatencyHistogram& latency(LoopStage stage) const {
    return histograms_[static_cast<std::size_t>(stage)];
  }
  can::Reason lastReason() const { return lastReason_; }

 private:
  struct Outcome {
    bool haveFrame = false;
    can::Reason reason = can::Reason::kNoFrame;  // when !haveFrame
    Frame frame;
    MonoNs gotNs = 0;
  };

  Outcome obtainFreeRunning(MonoNs now);
  Outcome obtainTriggered(MonoNs now);
  Outcome fromStatus(FrameStatus status, const Frame& frame, MonoNs now);
  void countSequence(std::uint32_t seq, bool countGaps);
  void localize(const Frame& frame, can::PoseGroup* group);
  void send(can::PoseGroup& group, const Frame* frame);
  void noteReason(can::Reason reason);
  void tickWatchdog(MonoNs now);
  void record(LoopStage stage, MonoNs ns) {
    histograms_[static_cast<std::size_t>(stage)].record(ns);
  }

  LoopParts parts_;
  LoopOptions options_;
  can::GroupEncoder encoder_;
  LoopCounters counters_;
  std::array<LatencyHistogram, kLoopStages> histograms_;

  MonoNs startNs_ = 0;
  MonoNs lastGroupNs_ = 0;
  MonoNs lastKickNs_ = 0;
  MonoNs lastStatusNs_ = 0;
  bool haveSeq_ = false;
  std::uint32_t lastSourceSeq_ = 0;
  std::uint64_t lastResets_ = 0;
  bool haveFrameEver_ = false;
  bool havePrior_ = false;
  PoseHint prior_;
  can::Reason lastReason_ = can::Reason::kStarting;
  std::uint64_t sameReasonGroups_ = 0;
  BusState lastBusState_ = BusState::kActive;
  bool ended_ = false;
  bool finished_ = false;
};

}  // namespace syclop
