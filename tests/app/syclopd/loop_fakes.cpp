// Scripted fakes of the hal interfaces and a candump-log receiver for the loop tests.
#include "loop_fakes.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "syclop/can/candump_log.hpp"

namespace syclop::test {

std::uint32_t frameId(const ImageView& image) {
  const std::uint8_t* p = image.row(0);
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

Image makeFrame(int width, int height, std::uint32_t id) {
  Image img(width, height, 90);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) img.at(i, j) = std::uint8_t((i + 3 * j + id) & 0xFF);
  for (int b = 0; b < 4; ++b) img.at(b, 0) = std::uint8_t(id >> (8 * b));
  return img;
}

Pose<double> fakePose(std::uint32_t id) {
  Pose<double> p;
  p.t = {953.5 + 50.0 * id, 901.4 + 10.0 * id, 513.0 - 0.2 * id};
  p.r = {degToRad(0.1), degToRad(-0.2), degToRad(106.0)};
  return p;
}

FrameLocalization FakeFrameLocalizer::localize(const ImageView& frame, const PoseHint* prior) {
  ++calls;
  if (prior != nullptr) ++callsWithPrior;
  FrameLocalization r;
  if (frame.width != width_ || frame.height != height_) {
    r.status = PoseStatus::kCorruptFrame;
    return r;
  }
  const std::uint32_t id = frameId(frame);
  r.extracted = 12;
  r.stageNs = {100000, 200000, 300000};
  if (prior != nullptr) {
    const auto t = trackingFailures.find(id);
    if (t != trackingFailures.end()) {
      r.status = t->second;
      return r;
    }
  }
  const auto f = failures.find(id);
  if (f != failures.end()) {
    r.status = f->second;
    r.inliers = 3;
    r.rmsPx = 4.5;
    return r;
  }
  r.valid = true;
  r.status = PoseStatus::kOk;
  r.pose = fakePose(id);
  r.covariance.setZero();
  r.covariance.diagonal() << 4.0, 4.0, 1.0, 1e-6, 1e-6, 4e-6;  // 2 mm, 2 mm, 1 mm, ...
  r.rmsPx = 0.4;
  r.inliers = 12;
  r.tracked = prior != nullptr;
  return r;
}

ScriptedSource::ScriptedSource(Clock& clock, int width, int height, MonoNs periodNs,
                               std::vector<Step> script)
    : clock_(clock), image_(width, height), periodNs_(periodNs), script_(std::move(script)) {}

FrameStatus ScriptedSource::acquire(MonoNs deadline, Frame* frame) {
  if (next_ >= script_.size()) return FrameStatus::kEnd;
  const Step step = script_[next_];
  if (step == Step::kLost) {
    ++next_;
    return FrameStatus::kLost;
  }
  const MonoNs t = clock_.now() + periodNs_;
  if (t > deadline) {
    clock_.sleepUntil(deadline);
    return FrameStatus::kTimeout;
  }
  clock_.sleepUntil(t);
  ++next_;
  if (step == Step::kReopen) {
    ++counters_.resets;
    seq_ = 0;  // a reopened driver counts from 0 again
  } else if (counters_.frames > 0) {
    ++seq_;
  }
  image_ = makeFrame(image_.width(), image_.height(), id_++);
  frame->image = image_.view();
  frame->captureNs = t;
  frame->seq = seq_;
  ++counters_.frames;
  return FrameStatus::kFrame;
}

BusState ScriptedCanSink::state() const {
  return calls_ >= offFrom && calls_ < offUntil ? BusState::kBusOff : BusState::kActive;
}

bool ScriptedCanSink::takeRecovered() {
  const bool r = recoveredPending_ && state() == BusState::kActive;
  if (r) recoveredPending_ = false;
  return r;
}

SendResult ScriptedCanSink::send(std::span<const CanFrame> frames) {
  SendResult r;
  if (state() == BusState::kBusOff) {
    r.dropped = int(frames.size());
    recoveredPending_ = true;
  } else {
    wire.insert(wire.end(), frames.begin(), frames.end());
    r.sent = int(frames.size());
  }
  ++calls_;
  counters_.sent += std::uint64_t(r.sent);
  counters_.dropped += std::uint64_t(r.dropped);
  return r;
}

TriggerStatus ScriptedTrigger::wait(MonoNs deadline, TriggerEvent* event) {
  // Edges already past are superseded by the newest past one.
  std::uint32_t missed = 0;
  while (next_ + 1 < edges_.size() && edges_[next_ + 1] <= clock_.now()) ++next_, ++missed;
  if (next_ >= edges_.size() || edges_[next_] > deadline) {
    clock_.sleepUntil(deadline);
    return TriggerStatus::kTimeout;
  }
  clock_.sleepUntil(edges_[next_]);
  event->timeNs = edges_[next_++];
  event->missed = missed;
  counters_.edges += missed + 1;
  event->seq = counters_.edges;
  return TriggerStatus::kEdge;
}

std::vector<ReceivedGroup> receiveGroups(const std::vector<CanFrame>& frames,
                                         std::uint32_t baseId) {
  std::vector<ReceivedGroup> out;
  can::E2eChecker checker(baseId);
  for (const CanFrame& f : frames) {
    const can::E2eResult e = checker.check(f);
    if (e.status == can::E2eStatus::kNotOurs) continue;
    if (e.kind == can::MessageKind::kStatus) out.emplace_back();
    if (out.empty()) continue;
    ReceivedGroup& g = out.back();
    ++g.frames;
    // A group's frames must be new and intact; a jump in the counter here would mean the
    // sender skipped one of its own messages.
    if (e.status != can::E2eStatus::kOk && e.status != can::E2eStatus::kInitial) g.e2eOk = false;
    switch (e.kind) {
      case can::MessageKind::kStatus:
        g.group.status = can::decodeStatus(f);
        break;
      case can::MessageKind::kPoseXy:
        g.group.xy = can::decodePoseXy(f);
        break;
      case can::MessageKind::kPoseZRz:
        g.group.zRz = can::decodePoseZRz(f);
        break;
      case can::MessageKind::kPoseTilt:
        g.group.tilt = can::decodePoseTilt(f);
        break;
      case can::MessageKind::kSigmaPos:
        g.group.sigmaPos = can::decodeSigmaPos(f);
        break;
      case can::MessageKind::kSigmaRot:
        g.group.sigmaRot = can::decodeSigmaRot(f);
        break;
      case can::MessageKind::kQuality:
        g.group.quality = can::decodeQuality(f);
        break;
    }
  }
  return out;
}

std::vector<ReceivedGroup> receiveLog(const std::string& path) {
  Result<std::vector<CandumpRecord>> log = loadCandumpLog(path);
  EXPECT_TRUE(log.ok()) << (log.ok() ? "" : log.error().message);
  if (!log) return {};
  std::vector<CanFrame> frames;
  for (const CandumpRecord& r : *log) frames.push_back(r.frame);
  return receiveGroups(frames);
}

std::vector<std::string> reasonNames(const std::vector<ReceivedGroup>& groups) {
  std::vector<std::string> names;
  for (const ReceivedGroup& g : groups) {
    const char* n = can::reasonName(g.group.status.reason);
    names.push_back(n ? n : "?");
  }
  return names;
}

LoopbackReceiver::LoopbackReceiver(int family) {
  const int fd = ::socket(family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  sockaddr_storage address{};
  socklen_t length = 0;
  if (family == AF_INET) {
    sockaddr_in* v4 = reinterpret_cast<sockaddr_in*>(&address);
    v4->sin_family = AF_INET;
    v4->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    length = sizeof *v4;
  } else {
    sockaddr_in6* v6 = reinterpret_cast<sockaddr_in6*>(&address);
    v6->sin6_family = AF_INET6;
    v6->sin6_addr = in6addr_loopback;
    length = sizeof *v6;
  }
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), length) < 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) < 0) {
    ::close(fd);
    return;
  }
  fd_ = fd;
  port_ = ntohs(family == AF_INET ? reinterpret_cast<sockaddr_in*>(&address)->sin_port
                                  : reinterpret_cast<sockaddr_in6*>(&address)->sin6_port);
}

LoopbackReceiver::~LoopbackReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

std::vector<std::string> LoopbackReceiver::receive(int quietMs) {
  std::vector<std::string> datagrams;
  pollfd p{fd_, POLLIN, 0};
  while (fd_ >= 0 && ::poll(&p, 1, quietMs) == 1) {
    char buffer[65536];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n < 0) break;
    datagrams.emplace_back(buffer, std::size_t(n));
  }
  return datagrams;
}

}  // namespace syclop::test
