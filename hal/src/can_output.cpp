// Reports to CAN groups: the product's statuses mapped to the wire's reason codes, units to the
// DBC's (degrees), and the bus's recovery marked on the group after it.
#include "syclop/hal/can_output.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

namespace syclop {

can::Reason canReason(PoseStatus status) {
  switch (status) {
    case PoseStatus::kOk:
      return can::Reason::kOk;
    case PoseStatus::kStarting:
      return can::Reason::kStarting;
    case PoseStatus::kNoFrame:
      return can::Reason::kNoFrame;
    case PoseStatus::kTriggerTimeout:
      return can::Reason::kTriggerTimeout;
    case PoseStatus::kCameraLost:
      return can::Reason::kCameraLost;
    case PoseStatus::kCorruptFrame:
      return can::Reason::kCorruptFrame;
    case PoseStatus::kTooFewPoints:
      return can::Reason::kTooFewPoints;
    case PoseStatus::kNoMatch:
      return can::Reason::kNoMatch;
    case PoseStatus::kAmbiguous:
      return can::Reason::kAmbiguous;
    case PoseStatus::kDiverged:
      return can::Reason::kDiverged;
    case PoseStatus::kHighRms:
      return can::Reason::kHighRms;
    case PoseStatus::kOverrun:
      return can::Reason::kOverrun;
    case PoseStatus::kStopping:
      return can::Reason::kStopping;
    case PoseStatus::kInternalError:
      return can::Reason::kInternalError;
  }
  return can::Reason::kInternalError;
}

can::PoseGroup canGroup(const PoseReport& report) {
  can::PoseGroup group;
  group.status.valid = report.valid();
  group.status.reason = canReason(report.status);
  group.status.frameSeq = std::uint32_t(report.frameSeq);
  group.status.latencyMs = report.latencyMs;
  group.status.source = report.source == PoseSource::kTracked       ? can::Source::kTracked
                        : report.source == PoseSource::kRelocalized ? can::Source::kRelocalized
                                                                    : can::Source::kGlobal;
  group.quality.reprojRmsPx = report.reprojRmsPx;
  group.quality.inliers = std::uint32_t(std::max(report.inliers, 0));
  group.quality.droppedFrames =
      std::uint32_t(std::min<std::uint64_t>(report.droppedFrames, 0xFFFFFFFFu));
  if (report.valid()) {
    const Pose<double>& pose = report.pose;
    group.xy = {pose.t.x(), pose.t.y()};
    group.zRz = {pose.t.z(), radToDeg(pose.r.z())};
    group.tilt = {radToDeg(pose.r.x()), radToDeg(pose.r.y())};
    group.sigmaPos = {report.sigma(0), report.sigma(1), report.sigma(2)};
    group.sigmaRot = {radToDeg(report.sigma(3)), radToDeg(report.sigma(4)),
                      radToDeg(report.sigma(5))};
  }
  return group;
}

CanOutput::CanOutput(CanSink& sink, std::uint32_t baseId, Log& log)
    : sink_(sink), encoder_(baseId), log_(log), lastState_(sink.state()) {}

void CanOutput::publish(const PoseReport& report) {
  can::PoseGroup group = canGroup(report);
  if (sink_.takeRecovered()) {
    group.status.valid = false;
    group.status.reason = can::Reason::kBusRecovered;
    log_.printf(LogLevel::kWarning, "CAN: group of frame %" PRIu64 " sent as BusRecovered%s%s",
                report.frameSeq, sink_.lastError()[0] ? ": " : "", sink_.lastError());
  }
  const std::array<CanFrame, can::kMessageCount> frames = encoder_.encode(group);
  sink_.send(frames);
}

void CanOutput::poll(MonoNs now) {
  sink_.poll(now);
  const BusState state = sink_.state();
  if (state == lastState_) return;
  const char* detail = sink_.lastError();
  log_.printf(state == BusState::kActive ? LogLevel::kNotice : LogLevel::kWarning, "CAN bus %s%s%s",
              busStateName(state), detail[0] ? ": " : "", detail);
  lastState_ = state;
}

void CanOutput::formatState(char* out, std::size_t size) const {
  std::snprintf(out, size, "bus %s", busStateName(sink_.state()));
}

void CanOutput::report(Log& log) const {
  const CanSinkCounters counters = sink_.counters();
  log.printf(LogLevel::kInfo,
             "CAN %" PRIu64 " sent, %" PRIu64 " dropped, %" PRIu64 " bus-off, %" PRIu64 " errors",
             counters.sent, counters.dropped, counters.busOffs, counters.errors);
}

}  // namespace syclop
