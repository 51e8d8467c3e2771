// The firmware loop: trigger -> frame -> localize (tracking, global fallback) -> one report to the
// pose output -> watchdog. Built once at start-up from the hal interfaces; step() allocates
// nothing. It knows no wire: the outputs (CAN, UDP) turn the report into theirs.
#pragma once

#include <array>
#include <csignal>
#include <cstddef>
#include <cstdint>

#include "alloc_checkpoint.hpp"
#include "exposure_controller.hpp"
#include "latency_histogram.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/frame_localizer.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_output.hpp"
#include "syclop/hal/trigger.hpp"
#include "syclop/hal/watchdog.hpp"

namespace syclop {

struct LoopTiming {
  // Free-running: a report goes out at least this often; no frame by then -> NoFrame. Triggered:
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
  bool tracking = true;                   // pass the last good pose as a prior
  MonoNs trackingMaxAgeNs = msToNs(500);  // a prior older than this is not used
};

// The parts the loop borrows; all outlive it. `trigger` null means free-running.
struct LoopParts {
  Clock& clock;
  FrameSource& source;
  Trigger* trigger;
  FrameLocalizer& localizer;
  PoseOutput& output;
  Watchdog& watchdog;
  Log& log;
  ExposureController* exposure = nullptr;  // null: the camera keeps its own exposure
};

// Latency stages kept per report, each in its own histogram.
enum class LoopStage : std::uint8_t {
  kAcquire,  // capture time stamp -> frame in the loop's hands (driver and queue delay)
  kExtract,  // localizer stages, as the localizer reports them
  kMatch,
  kRefine,
  kLocalize,  // the whole localize() call(s), fallback included
  kPublish,   // hand the report to the output (encoding and sending included)
  kTotal,     // capture time stamp -> report handed to the output (its latency)
};
inline constexpr int kLoopStages = 7;
const char* loopStageName(LoopStage stage);

struct LoopCounters {
  std::uint64_t steps = 0;
  std::uint64_t reports = 0;  // reports handed to the output
  std::uint64_t validReports = 0;
  std::uint64_t framesSeen = 0;   // frames captured since start (FrameSeq), gaps included
  std::uint64_t dropped = 0;      // captured but never turned into a report
  std::uint64_t staleFrames = 0;  // triggered: captured before the edge, skipped by design
  std::uint64_t fallbacks = 0;    // tracking failed, global search tried
  std::uint64_t relocalized = 0;  // valid from the global search while a track was followed
  std::uint64_t missedEdges = 0;  // trigger edges superseded while busy
  std::array<std::uint64_t, kPoseStatusCount> statuses{};  // reports per status
};

class PoseLoop {
 public:
  PoseLoop(const LoopParts& parts, const LoopOptions& options);

  enum class StepResult : std::uint8_t { kContinue, kEnd };
  // One cycle: waits for a frame (or the deadline), localizes, publishes exactly one report.
  // kEnd when a finite source has ended or the output has failed for good (fatalError()).
  StepResult step();

  // Steps until *stop is set, a finite source ends or the output fails for good, then publishes
  // the Stopping report. Logs a latency report whenever *report is set (and clears it). Returns
  // the number of reports published.
  std::uint64_t run(const volatile std::sig_atomic_t* stop, volatile std::sig_atomic_t* report);

  // The last report, invalid with `status` (Stopping); tells the watchdog.
  void finish(PoseStatus status = PoseStatus::kStopping);

  // Per-stage latency lines into the log (SIGUSR1), and the one-line summary for STATUS=.
  void report();
  void formatStatus(char* out, std::size_t size) const;

  const LoopCounters& counters() const { return counters_; }
  const LatencyHistogram& latency(LoopStage stage) const {
    return histograms_[static_cast<std::size_t>(stage)];
  }
  PoseStatus lastStatus() const { return lastStatus_; }
  // The output's reason for ending the loop; empty while it can deliver.
  const char* fatalError() const { return parts_.output.fatalError(); }

 private:
  struct Outcome {
    bool haveFrame = false;
    PoseStatus status = PoseStatus::kNoFrame;  // when !haveFrame
    Frame frame;
    MonoNs gotNs = 0;
  };

  Outcome obtainFreeRunning(MonoNs now);
  Outcome obtainTriggered(MonoNs now);
  Outcome fromStatus(FrameStatus status, const Frame& frame, MonoNs now);
  void countSequence(std::uint32_t seq, bool countGaps);
  void localize(const Frame& frame, PoseReport* report);
  void publish(PoseReport& report);
  void noteStatus(PoseStatus status);
  void tickWatchdog(MonoNs now);
  void record(LoopStage stage, MonoNs ns) {
    histograms_[static_cast<std::size_t>(stage)].record(ns);
  }

  LoopParts parts_;
  AllocCheckpoint checkpoint_;  // an allocation tracer hears of each report (its count so far)
  LoopOptions options_;
  LoopCounters counters_;
  std::array<LatencyHistogram, kLoopStages> histograms_;

  MonoNs startNs_ = 0;
  MonoNs lastReportNs_ = 0;
  MonoNs lastStatusNs_ = 0;
  bool haveSeq_ = false;
  std::uint32_t lastSourceSeq_ = 0;
  std::uint64_t lastResets_ = 0;
  bool haveFrameEver_ = false;
  bool havePrior_ = false;
  PoseHint prior_;
  PoseStatus lastStatus_ = PoseStatus::kStarting;
  std::uint64_t sameStatusReports_ = 0;
  bool ended_ = false;
  bool finished_ = false;
};

}  // namespace syclop
