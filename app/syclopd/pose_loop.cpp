// The firmware loop. Every fault becomes an invalid group with its reason, never a stall: the
// bus hears from syclopd at least once per cycle deadline while it runs (board/can/README.md).
#include "pose_loop.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>

namespace syclop {

namespace {

// A jump this large in a source's sequence is a restart of its counter, not lost frames.
constexpr std::uint32_t kMaxSequenceStep = 1u << 20;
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
    case LoopStage::kSend:
      return "send";
    case LoopStage::kTotal:
      return "total";
  }
  return "?";
}

PoseLoop::PoseLoop(const LoopParts& parts, const LoopOptions& options)
    : parts_(parts), options_(options), encoder_(options.baseId) {
  startNs_ = parts_.clock.now();
  lastGroupNs_ = startNs_;
  lastKickNs_ = startNs_;
  lastStatusNs_ = startNs_;
  lastResets_ = parts_.source.counters().resets;
  lastBusState_ = parts_.sink.state();
}

void PoseLoop::countSequence(std::uint32_t seq, bool countGaps) {
  const std::uint64_t resets = parts_.source.counters().resets;
  std::uint32_t step = 1;
  if (haveSeq_ && resets == lastResets_) {
    step = seq - lastSourceSeq_;  // modulo 2^32: a wrapping counter stays continuous
    if (step == 0 || step > kMaxSequenceStep) step = 1;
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
      o.reason = can::Reason::kCorruptFrame;
      return o;
    case FrameStatus::kTimeout:
      o.reason = !haveFrameEver_ && now - startNs_ < options_.timing.startupGraceNs
                     ? can::Reason::kStarting
                     : can::Reason::kNoFrame;
      return o;
    case FrameStatus::kLost:
      // The source answers at once while it resets; keep the bus at the deadline rate.
      parts_.clock.sleepUntil(lastGroupNs_ + options_.timing.cycleDeadlineNs);
      o.reason = can::Reason::kCameraLost;
      return o;
    case FrameStatus::kEnd:
      ended_ = true;
      o.reason = can::Reason::kStopping;
      return o;
  }
  o.reason = can::Reason::kInternalError;
  return o;
}

PoseLoop::Outcome PoseLoop::obtainFreeRunning(MonoNs now) {
  const MonoNs deadline = std::max(lastGroupNs_ + options_.timing.cycleDeadlineNs, now);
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
  const MonoNs deadline = std::max(lastGroupNs_ + options_.timing.cycleDeadlineNs, now);
  TriggerEvent edge;
  const TriggerStatus ts = parts_.trigger->wait(deadline, &edge);
  if (ts != TriggerStatus::kEdge) {
    if (ts == TriggerStatus::kError) parts_.clock.sleepUntil(deadline);
    Outcome o;
    o.reason = !haveFrameEver_ && parts_.clock.now() - startNs_ < options_.timing.startupGraceNs
                   ? can::Reason::kStarting
                   : can::Reason::kNoFrame;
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
      o.reason = can::Reason::kTriggerTimeout;
      return o;
    }
    return fromStatus(s, frame, parts_.clock.now());
  }
  Outcome o;
  o.reason = can::Reason::kTriggerTimeout;
  return o;
}

void PoseLoop::localize(const Frame& frame, can::PoseGroup* g) {
  const MonoNs t0 = parts_.clock.now();
  const bool usePrior = options_.tracking && havePrior_ &&
                        frame.captureNs - prior_.captureNs <= options_.trackingMaxAgeNs;
  FrameLocalization r = parts_.localizer.localize(frame.image, usePrior ? &prior_ : nullptr);
  if (!r.valid && usePrior && r.reason != can::Reason::kCorruptFrame &&
      !parts_.localizer.fallsBackItself()) {
    ++counters_.fallbacks;
    r = parts_.localizer.localize(frame.image, nullptr);
  }
  const MonoNs t1 = parts_.clock.now();
  record(LoopStage::kLocalize, t1 - t0);
  record(LoopStage::kExtract, r.stageNs[0]);
  record(LoopStage::kMatch, r.stageNs[1]);
  record(LoopStage::kRefine, r.stageNs[2]);

  bool valid = r.valid && r.reason == can::Reason::kOk;
  can::Reason reason =
      valid ? can::Reason::kOk
            : (r.reason == can::Reason::kOk ? can::Reason::kInternalError : r.reason);
  if (valid && !finitePose(r.pose)) valid = false, reason = can::Reason::kInternalError;
  if (valid && t1 - frame.captureNs > options_.timing.maxLatencyNs)
    valid = false, reason = can::Reason::kOverrun;

  g->status.valid = valid;
  g->status.reason = reason;
  g->quality.reprojRmsPx = r.rmsPx;
  g->quality.inliers = std::uint32_t(std::max(r.inliers, 0));
  if (valid) {
    g->xy = {r.pose.t.x(), r.pose.t.y()};
    g->zRz = {r.pose.t.z(), radToDeg(r.pose.r.z())};
    g->tilt = {radToDeg(r.pose.r.x()), radToDeg(r.pose.r.y())};
    g->sigmaPos = {r.sigma(0), r.sigma(1), r.sigma(2)};
    g->sigmaRot = {radToDeg(r.sigma(3)), radToDeg(r.sigma(4)), radToDeg(r.sigma(5))};
    prior_.pose = r.pose;
    prior_.captureNs = frame.captureNs;
    havePrior_ = true;
  }
}

void PoseLoop::send(can::PoseGroup& g, const Frame* frame) {
  if (parts_.sink.takeRecovered()) {
    // Frames queued before the bus-off may be gone: one marked group to resynchronise on.
    g.status.valid = false;
    g.status.reason = can::Reason::kBusRecovered;
  }
  if (!g.status.valid && g.status.reason == can::Reason::kOk)
    g.status.reason = can::Reason::kInternalError;
  g.status.frameSeq = std::uint32_t(counters_.framesSeen ? counters_.framesSeen - 1 : 0);
  g.quality.droppedFrames = std::uint32_t(std::min<std::uint64_t>(counters_.dropped, 0xFFFFFFFFu));

  const MonoNs t0 = parts_.clock.now();
  if (frame != nullptr) g.status.latencyMs = nsToMs(t0 - frame->captureNs);
  const std::array<CanFrame, can::kMessageCount> frames = encoder_.encode(g);
  parts_.sink.send(frames);
  const MonoNs t1 = parts_.clock.now();
  record(LoopStage::kSend, t1 - t0);
  if (frame != nullptr) record(LoopStage::kTotal, t0 - frame->captureNs);

  ++counters_.groups;
  if (g.status.valid) ++counters_.validGroups;
  ++counters_.reasons[static_cast<std::size_t>(g.status.reason) & 15];
  noteReason(g.status.reason);
  lastGroupNs_ = t1;
}

void PoseLoop::noteReason(can::Reason reason) {
  if (reason == lastReason_) {
    ++sameReasonGroups_;
    return;
  }
  const char* was = can::reasonName(lastReason_);
  const char* now = can::reasonName(reason);
  if (reason == can::Reason::kOk) {
    parts_.log.printf(LogLevel::kNotice, "pose valid (after %" PRIu64 " groups of %s)",
                      sameReasonGroups_ + 1, was ? was : "?");
  } else {
    const char* detail = "";
    if (reason == can::Reason::kCameraLost || reason == can::Reason::kCorruptFrame)
      detail = parts_.source.lastError();
    else if (reason == can::Reason::kBusRecovered)
      detail = parts_.sink.lastError();
    else if (reason == can::Reason::kNoFrame && parts_.trigger != nullptr)
      detail = parts_.trigger->lastError();
    parts_.log.printf(LogLevel::kWarning, "no pose: %s%s%s (frame %" PRIu64 ")", now ? now : "?",
                      detail[0] ? ": " : "", detail,
                      counters_.framesSeen ? counters_.framesSeen - 1 : 0);
  }
  lastReason_ = reason;
  sameReasonGroups_ = 0;
}

void PoseLoop::tickWatchdog(MonoNs now) {
  const MonoNs interval = parts_.watchdog.intervalNs();
  if (interval == 0 || now - lastKickNs_ >= interval / 2) {
    parts_.watchdog.kick();
    lastKickNs_ = now;
  }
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
  parts_.sink.poll(now);
  const BusState bus = parts_.sink.state();
  if (bus != lastBusState_) {
    const char* detail = parts_.sink.lastError();
    parts_.log.printf(bus == BusState::kActive ? LogLevel::kNotice : LogLevel::kWarning,
                      "CAN bus %s%s%s", busStateName(bus), detail[0] ? ": " : "", detail);
    lastBusState_ = bus;
  }

  Outcome o = parts_.trigger != nullptr ? obtainTriggered(now) : obtainFreeRunning(now);
  if (ended_) return StepResult::kEnd;

  can::PoseGroup g;
  if (o.haveFrame) {
    haveFrameEver_ = true;
    localize(o.frame, &g);
    // Exposure for the frames to come, from this one while the driver still lends it.
    if (parts_.exposure != nullptr) parts_.exposure->observe(o.frame.image);
    const Frame done = o.frame;
    parts_.source.release(o.frame);  // back to the driver before the bus work
    send(g, &done);
  } else {
    g.status.valid = false;
    g.status.reason = o.reason;
    g.quality.inliers = 0;
    send(g, nullptr);
  }
  tickWatchdog(parts_.clock.now());
  return StepResult::kContinue;
}

void PoseLoop::finish(can::Reason reason) {
  if (finished_) return;
  can::PoseGroup g;
  g.status.valid = false;
  g.status.reason = reason;
  send(g, nullptr);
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
  finish(can::Reason::kStopping);
  return counters_.groups;
}

void PoseLoop::formatStatus(char* out, std::size_t size) const {
  const LatencyHistogram& total = latency(LoopStage::kTotal);
  const char* reason = can::reasonName(lastReason_);
  std::snprintf(
      out, size,
      "%s; %" PRIu64 " groups, %.1f%% valid; latency p50 %.1f p99 %.1f ms; dropped %" PRIu64
      "; bus %s",
      reason ? reason : "?", counters_.groups,
      counters_.groups ? 100.0 * double(counters_.validGroups) / double(counters_.groups) : 0.0,
      nsToMs(total.quantile(0.5)), nsToMs(total.quantile(0.99)), counters_.dropped,
      busStateName(parts_.sink.state()));
}

void PoseLoop::report() {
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
  const PoseSinkCounters sc = parts_.sink.counters();
  parts_.log.printf(LogLevel::kInfo,
                    "frames %" PRIu64 " seen, %" PRIu64 " dropped, %" PRIu64 " stale, %" PRIu64
                    " corrupt, %" PRIu64 " camera resets; %" PRIu64 " fallbacks; CAN %" PRIu64
                    " sent, %" PRIu64 " dropped, %" PRIu64 " bus-off",
                    counters_.framesSeen, counters_.dropped, counters_.staleFrames, fc.corrupt,
                    fc.resets, counters_.fallbacks, sc.sent, sc.dropped, sc.busOffs);
}

}  // namespace syclop
