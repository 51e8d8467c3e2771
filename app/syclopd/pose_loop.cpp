// The firmware loop. Every fault becomes an invalid report with its status, never a stall: the
// outputs hear from syclopd at least once per cycle deadline while it runs (board/can/README.md).
#include "pose_loop.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "resident_memory.hpp"

namespace syclop {

namespace {

// Frames pulled in one triggered step while looking for the one after the edge.
constexpr int kMaxStaleFrames = 64;

bool finitePose(const Pose<double>& p) {
  return p.t.allFinite() && p.r.allFinite();
}

}  // namespace

const char* loopStageName(LoopStage stage) {
  switch (stage) {
    case LoopStage::kAcquire:
      return "acquire";
    case LoopStage::kExtract:
      return "extract";
    case LoopStage::kMatch:
      return "match";
    case LoopStage::kRefine:
      return "refine";
    case LoopStage::kLocalize:
      return "localize";
    case LoopStage::kPublish:
      return "publish";
    case LoopStage::kTotal:
      return "total";
  }
  return "?";
}

PoseLoop::PoseLoop(const LoopParts& parts, const LoopOptions& options)
    : parts_(parts), options_(options) {
  startNs_ = parts_.clock.now();
  lastReportNs_ = startNs_;
  lastStatusNs_ = startNs_;
  lastResets_ = parts_.source.counters().resets;
}

void PoseLoop::countSequence(std::uint32_t seq, bool countGaps) {
  const std::uint64_t resets = parts_.source.counters().resets;
  std::uint32_t step = 1;
  if (haveSeq_ && resets == lastResets_) {
    step = sequenceStep(lastSourceSeq_, seq);
  }
  haveSeq_ = true;
  lastResets_ = resets;
  lastSourceSeq_ = seq;
  counters_.framesSeen += step;
  if (countGaps) counters_.dropped += step - 1;
}

PoseLoop::Outcome PoseLoop::fromStatus(FrameStatus status, const Frame& frame, MonoNs now) {
  Outcome o;
  switch (status) {
    case FrameStatus::kFrame:
      o.haveFrame = true;
      o.frame = frame;
      o.gotNs = now;
      countSequence(frame.seq, parts_.trigger == nullptr);
      record(LoopStage::kAcquire, now - frame.captureNs);
      return o;
    case FrameStatus::kCorrupt:
      countSequence(frame.seq, parts_.trigger == nullptr);
      ++counters_.dropped;
      o.status = PoseStatus::kCorruptFrame;
      return o;
    case FrameStatus::kTimeout:
      o.status = !haveFrameEver_ && now - startNs_ < options_.timing.startupGraceNs
                     ? PoseStatus::kStarting
                     : PoseStatus::kNoFrame;
      return o;
    case FrameStatus::kLost:
      // The source answers at once while it resets; keep the outputs at the deadline rate.
      parts_.clock.sleepUntil(lastReportNs_ + options_.timing.cycleDeadlineNs);
      o.status = PoseStatus::kCameraLost;
      return o;
    case FrameStatus::kEnd:
      ended_ = true;
      o.status = PoseStatus::kStopping;
      return o;
  }
  o.status = PoseStatus::kInternalError;
  return o;
}

PoseLoop::Outcome PoseLoop::obtainFreeRunning(MonoNs now) {
  const MonoNs deadline = std::max(lastReportNs_ + options_.timing.cycleDeadlineNs, now);
  Frame frame;
  const FrameStatus status = parts_.source.acquire(deadline, &frame);
  Outcome o = fromStatus(status, frame, parts_.clock.now());
  // Frames that came while we were busy: only the newest is worth localizing.
  while (o.haveFrame && parts_.source.pending()) {
    Frame newer;
    const FrameStatus s = parts_.source.acquire(parts_.clock.now(), &newer);
    if (s == FrameStatus::kFrame) {
      parts_.source.release(o.frame);
      ++counters_.dropped;
      o = fromStatus(s, newer, parts_.clock.now());
    } else if (s == FrameStatus::kCorrupt) {
      countSequence(newer.seq, true);
      ++counters_.dropped;
    } else {
      break;
    }
  }
  return o;
}

PoseLoop::Outcome PoseLoop::obtainTriggered(MonoNs now) {
  const MonoNs deadline = std::max(lastReportNs_ + options_.timing.cycleDeadlineNs, now);
  TriggerEvent edge;
  const TriggerStatus ts = parts_.trigger->wait(deadline, &edge);
  if (ts != TriggerStatus::kEdge) {
    if (ts == TriggerStatus::kError) parts_.clock.sleepUntil(deadline);
    Outcome o;
    o.status = !haveFrameEver_ && parts_.clock.now() - startNs_ < options_.timing.startupGraceNs
                   ? PoseStatus::kStarting
                   : PoseStatus::kNoFrame;
    return o;
  }
  counters_.missedEdges += edge.missed;
  counters_.dropped += edge.missed;

  // The frame for an edge is the first one captured after it; older ones are skipped.
  const MonoNs frameDeadline =
      std::max(edge.timeNs + options_.timing.triggerFrameTimeoutNs, parts_.clock.now());
  for (int i = 0; i < kMaxStaleFrames; ++i) {
    Frame frame;
    const FrameStatus s = parts_.source.acquire(frameDeadline, &frame);
    const bool frameLike = s == FrameStatus::kFrame || s == FrameStatus::kCorrupt;
    if (frameLike && frame.captureNs <= edge.timeNs) {
      countSequence(frame.seq, false);
      if (s == FrameStatus::kFrame) parts_.source.release(frame);
      ++counters_.staleFrames;
      continue;
    }
    if (s == FrameStatus::kTimeout) {
      Outcome o;
      o.status = PoseStatus::kTriggerTimeout;
      return o;
    }
    return fromStatus(s, frame, parts_.clock.now());
  }
  Outcome o;
  o.status = PoseStatus::kTriggerTimeout;
  return o;
}

void PoseLoop::localize(const Frame& frame, PoseReport* report) {
  const MonoNs t0 = parts_.clock.now();
  const bool usePrior = options_.tracking && havePrior_ &&
                        frame.captureNs - prior_.captureNs <= options_.trackingMaxAgeNs;
  FrameLocalization r = parts_.localizer.localize(frame.image, usePrior ? &prior_ : nullptr);
  if (!r.valid && usePrior && r.status != PoseStatus::kCorruptFrame &&
      !parts_.localizer.fallsBackItself()) {
    ++counters_.fallbacks;
    r = parts_.localizer.localize(frame.image, nullptr);
  }
  const MonoNs t1 = parts_.clock.now();
  record(LoopStage::kLocalize, t1 - t0);
  record(LoopStage::kExtract, r.stageNs[0]);
  record(LoopStage::kMatch, r.stageNs[1]);
  record(LoopStage::kRefine, r.stageNs[2]);

  // A valid result must say Ok, and an invalid one must not: either slip is the engine's bug.
  PoseStatus status = PoseStatus::kOk;
  if (!r.valid || r.status != PoseStatus::kOk)
    status = r.status == PoseStatus::kOk ? PoseStatus::kInternalError : r.status;
  if (status == PoseStatus::kOk && !finitePose(r.pose)) status = PoseStatus::kInternalError;
  if (status == PoseStatus::kOk && t1 - frame.captureNs > options_.timing.maxLatencyNs)
    status = PoseStatus::kOverrun;

  report->status = status;
  report->haveFrame = true;
  report->captureNs = frame.captureNs;
  report->localizeMs = nsToMs(t1 - t0);
  report->reprojRmsPx = r.rmsPx;
  report->inliers = std::max(r.inliers, 0);
  if (status == PoseStatus::kOk) {
    report->pose = r.pose;
    report->covariance = r.covariance;
    // A global fix while a track was followed: the robot was moved (or the track was wrong).
    report->source = r.tracked  ? PoseSource::kTracked
                     : usePrior ? PoseSource::kRelocalized
                                : PoseSource::kGlobal;
    if (report->source == PoseSource::kRelocalized) {
      ++counters_.relocalized;
      parts_.log.printf(
          LogLevel::kNotice,
          "re-localized globally: the pose is %.0f mm from the track's (frame %" PRIu64 ")",
          (r.pose.t - prior_.pose.t).head<2>().norm(), frame.seq);
    }
    prior_.pose = r.pose;
    prior_.captureNs = frame.captureNs;
    havePrior_ = true;
  }
}

void PoseLoop::publish(PoseReport& report) {
  report.frameSeq = counters_.framesSeen ? counters_.framesSeen - 1 : 0;
  report.droppedFrames = counters_.dropped;

  const MonoNs t0 = parts_.clock.now();
  if (report.haveFrame) report.latencyMs = nsToMs(t0 - report.captureNs);
  parts_.output.publish(report);
  const MonoNs t1 = parts_.clock.now();
  record(LoopStage::kPublish, t1 - t0);
  if (report.haveFrame) record(LoopStage::kTotal, t0 - report.captureNs);

  ++counters_.reports;
  if (report.valid()) ++counters_.validReports;
  const std::size_t index = static_cast<std::size_t>(report.status);
  if (index < counters_.statuses.size()) ++counters_.statuses[index];
  noteStatus(report.status);
  lastReportNs_ = t1;
}

void PoseLoop::noteStatus(PoseStatus status) {
  if (status == lastStatus_) {
    ++sameStatusReports_;
    return;
  }
  const char* was = poseStatusName(lastStatus_);
  const char* now = poseStatusName(status);
  if (status == PoseStatus::kOk) {
    parts_.log.printf(LogLevel::kNotice, "pose valid (after %" PRIu64 " reports of %s)",
                      sameStatusReports_ + 1, was);
  } else {
    const char* detail = "";
    if (status == PoseStatus::kCameraLost || status == PoseStatus::kCorruptFrame)
      detail = parts_.source.lastError();
    else if (status == PoseStatus::kNoFrame && parts_.trigger != nullptr)
      detail = parts_.trigger->lastError();
    parts_.log.printf(LogLevel::kWarning, "no pose: %s%s%s (frame %" PRIu64 ")", now,
                      detail[0] ? ": " : "", detail,
                      counters_.framesSeen ? counters_.framesSeen - 1 : 0);
  }
  lastStatus_ = status;
  sameStatusReports_ = 0;
}

void PoseLoop::tickWatchdog(MonoNs now) {
  // Every step: a step can last a whole cycle deadline, so any rate limit on top of it adds to
  // the longest gap systemd sees (a limit of half the interval with steps just under it let two
  // kicks come almost a whole interval apart). sd_notify sends one datagram per kick and, on the
  // emulated board's fault stage, allocated nothing on the loop thread; its time is not
  // benchmarked.
  parts_.watchdog.kick();
  if (now - lastStatusNs_ >= options_.timing.statusPeriodNs) {
    char line[200];
    formatStatus(line, sizeof line);
    parts_.watchdog.status(line);
    lastStatusNs_ = now;
  }
}

PoseLoop::StepResult PoseLoop::step() {
  if (ended_ || finished_) return StepResult::kEnd;
  ++counters_.steps;
  const MonoNs now = parts_.clock.now();
  parts_.output.poll(now);

  Outcome o = parts_.trigger != nullptr ? obtainTriggered(now) : obtainFreeRunning(now);
  if (ended_) return StepResult::kEnd;

  PoseReport report;
  if (o.haveFrame) {
    haveFrameEver_ = true;
    localize(o.frame, &report);
    // Exposure for the frames to come, from this one while the driver still lends it.
    if (parts_.exposure != nullptr) parts_.exposure->observe(o.frame.image);
    parts_.source.release(o.frame);  // back to the driver before the output's work
  } else {
    report.status = o.status;
  }
  publish(report);
  tickWatchdog(parts_.clock.now());
  if (parts_.output.fatalError()[0] != '\0') {
    ended_ = true;
    return StepResult::kEnd;
  }
  return StepResult::kContinue;
}

void PoseLoop::finish(PoseStatus status) {
  if (finished_) return;
  PoseReport report;
  report.status = status;
  publish(report);
  parts_.watchdog.stopping();
  finished_ = true;
}

std::uint64_t PoseLoop::run(const volatile std::sig_atomic_t* stop,
                            volatile std::sig_atomic_t* report) {
  while (stop == nullptr || *stop == 0) {
    if (report != nullptr && *report != 0) {
      *report = 0;
      this->report();
    }
    if (step() == StepResult::kEnd) break;
  }
  finish(PoseStatus::kStopping);
  return counters_.reports;
}

void PoseLoop::formatStatus(char* out, std::size_t size) const {
  const LatencyHistogram& total = latency(LoopStage::kTotal);
  char outputState[120];
  parts_.output.formatState(outputState, sizeof outputState);
  std::snprintf(
      out, size,
      "%s; %" PRIu64 " reports, %.1f%% valid; latency p50 %.1f p99 %.1f ms; dropped %" PRIu64
      "; %s",
      poseStatusName(lastStatus_), counters_.reports,
      counters_.reports ? 100.0 * double(counters_.validReports) / double(counters_.reports) : 0.0,
      nsToMs(total.quantile(0.5)), nsToMs(total.quantile(0.99)), counters_.dropped, outputState);
}

void PoseLoop::report() {
  checkpoint_("report", counters_.steps);
  char line[200];
  formatStatus(line, sizeof line);
  parts_.log.write(LogLevel::kInfo, line);
  for (int s = 0; s < kLoopStages; ++s) {
    const LatencyHistogram& h = histograms_[std::size_t(s)];
    parts_.log.printf(LogLevel::kInfo,
                      "latency %-8s n %" PRIu64 " mean %.2f p50 %.2f p90 %.2f p99 %.2f max %.2f ms",
                      loopStageName(LoopStage(s)), h.count(), nsToMs(h.mean()),
                      nsToMs(h.quantile(0.5)), nsToMs(h.quantile(0.9)), nsToMs(h.quantile(0.99)),
                      nsToMs(h.max()));
  }
  const FrameSourceCounters fc = parts_.source.counters();
  parts_.log.printf(LogLevel::kInfo,
                    "frames %" PRIu64 " seen, %" PRIu64 " dropped, %" PRIu64 " stale, %" PRIu64
                    " corrupt, %" PRIu64 " camera resets; %" PRIu64 " fallbacks, %" PRIu64
                    " re-localized",
                    counters_.framesSeen, counters_.dropped, counters_.staleFrames, fc.corrupt,
                    fc.resets, counters_.fallbacks, counters_.relocalized);
  const ResidentMemory memory = readResidentMemory();
  parts_.log.printf(LogLevel::kInfo, "memory: resident %ld kB, peak %ld kB", memory.residentKiB,
                    memory.peakKiB);
  parts_.output.report(parts_.log);
}

}  // namespace syclop
