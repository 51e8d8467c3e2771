// Fakes for the loop tests whose behaviour the test scripts: a localizer that reads a frame id
// from the pixels, a frame source with scripted camera faults, a CAN sink with scripted bus-off,
// a trigger with scripted edges; a reader that turns a candump log back into groups; and a UDP
// socket on a loopback port, as a navigation computer would listen.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/can/protocol.hpp"
#include "syclop/hal/can_sink.hpp"
#include "syclop/hal/frame_localizer.hpp"
#include "syclop/hal/frame_source.hpp"
#include "syclop/hal/trigger.hpp"

namespace syclop::test {

// The id a test frame carries in its first four pixels (little-endian), and a frame with it.
std::uint32_t frameId(const ImageView& image);
Image makeFrame(int width, int height, std::uint32_t id);

// The pose the fake localizer gives frame `id`: 50 mm steps along x, 10 mm along y.
Pose<double> fakePose(std::uint32_t id);

// Localizes by reading the frame id. `failures` maps an id to the status it is refused with;
// `trackingFailures` are refused only when a prior is given (so the global fallback succeeds).
// Allocates nothing in localize().
class FakeFrameLocalizer final : public FrameLocalizer {
 public:
  FakeFrameLocalizer(int width, int height) : width_(width), height_(height) {}
  FrameLocalization localize(const ImageView& frame, const PoseHint* prior) override;
  int width() const override { return width_; }
  int height() const override { return height_; }

  std::map<std::uint32_t, PoseStatus> failures;
  std::map<std::uint32_t, PoseStatus> trackingFailures;
  int calls = 0;
  int callsWithPrior = 0;

 private:
  int width_, height_;
};

// A camera whose every acquire() follows a script: a good frame (id = its seq), kLost, or a
// counter reset (the driver reopened). Each scripted frame is captured one period after the
// previous one on the clock given.
class ScriptedSource final : public FrameSource {
 public:
  enum class Step { kFrame, kLost, kReopen };
  ScriptedSource(Clock& clock, int width, int height, MonoNs periodNs, std::vector<Step> script);

  FrameStatus acquire(MonoNs deadline, Frame* frame) override;
  void release(const Frame&) override {}
  bool pending() override { return false; }
  int width() const override { return image_.width(); }
  int height() const override { return image_.height(); }
  FrameSourceCounters counters() const override { return counters_; }
  const char* lastError() const override { return "camera unplugged (scripted)"; }

 private:
  Clock& clock_;
  Image image_;
  MonoNs periodNs_;
  std::vector<Step> script_;
  std::size_t next_ = 0;
  std::uint32_t seq_ = 0;
  std::uint32_t id_ = 0;
  FrameSourceCounters counters_;
};

// Records the frames that reach "the wire"; between groups `offFrom` and `offUntil` (counted in
// send() calls, 0-based) the bus is off and frames are dropped; after it comes back,
// takeRecovered() is true once.
class ScriptedCanSink final : public CanSink {
 public:
  SendResult send(std::span<const CanFrame> frames) override;
  void poll(MonoNs) override {}
  BusState state() const override;
  bool takeRecovered() override;
  CanSinkCounters counters() const override { return counters_; }
  const char* lastError() const override { return state() == BusState::kBusOff ? "bus-off" : ""; }
  const char* fatalError() const override { return ""; }

  int offFrom = -1;
  int offUntil = -1;
  std::vector<CanFrame> wire;

 private:
  int calls_ = 0;
  bool recoveredPending_ = false;
  CanSinkCounters counters_;
};

// Edges at the given times (ns on the test's clock).
class ScriptedTrigger final : public Trigger {
 public:
  ScriptedTrigger(Clock& clock, std::vector<MonoNs> edges) : clock_(clock), edges_(edges) {}
  TriggerStatus wait(MonoNs deadline, TriggerEvent* event) override;
  TriggerCounters counters() const override { return counters_; }
  const char* lastError() const override { return ""; }

 private:
  Clock& clock_;
  std::vector<MonoNs> edges_;
  std::size_t next_ = 0;
  TriggerCounters counters_;
};

// One group as a receiver sees it, every frame E2E-checked.
struct ReceivedGroup {
  can::PoseGroup group;
  int frames = 0;     // messages that made it (7 for a whole group)
  bool e2eOk = true;  // every frame passed E2eChecker
};
std::vector<ReceivedGroup> receiveGroups(const std::vector<CanFrame>& frames,
                                         std::uint32_t baseId = can::kDefaultBaseId);
std::vector<ReceivedGroup> receiveLog(const std::string& path);

// Reasons in order, as DBC names ("Ok", "NoFrame", ...), for readable test failures.
std::vector<std::string> reasonNames(const std::vector<ReceivedGroup>& groups);

// A datagram socket bound to an ephemeral port of the loopback address of `family` (AF_INET,
// AF_INET6). fd < 0 when that cannot be done (a machine without IPv6).
class LoopbackReceiver {
 public:
  explicit LoopbackReceiver(int family);
  ~LoopbackReceiver();
  LoopbackReceiver(const LoopbackReceiver&) = delete;
  LoopbackReceiver& operator=(const LoopbackReceiver&) = delete;

  int fd() const { return fd_; }
  std::uint16_t port() const { return port_; }
  // The datagrams that arrive, until none has for `quietMs`.
  std::vector<std::string> receive(int quietMs = 300);

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

}  // namespace syclop::test
