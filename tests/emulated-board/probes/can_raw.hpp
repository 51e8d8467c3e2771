// SocketCAN raw sockets for the board programs (can_probe, vivid_feed): one bound to an interface,
// a bounded wait for one frame, and the fault stage's phase markers. A program that calls
// stopOnSignals() has its waits end (as timeouts) on SIGTERM or SIGINT, so it can finish what it
// writes.
#pragma once

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "probe_util.hpp"

namespace syclop::board {

inline volatile sig_atomic_t gStopRequested = 0;

inline bool stopRequested() {
  return gStopRequested != 0;
}

// SIGTERM and SIGINT set the stop flag and interrupt blocking calls (no SA_RESTART).
inline void stopOnSignals() {
  struct sigaction sa {};
  sa.sa_handler = [](int) { gStopRequested = 1; };
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
}

// A raw CAN socket bound to `iface`, or an invalid one after printing why.
inline UniqueFd openRaw(const std::string& iface) {
  unsigned index = ::if_nametoindex(iface.c_str());
  if (index == 0) {
    fail("no network interface %s (is vcan loaded and %s created?)", iface.c_str(), iface.c_str());
    return {};
  }
  UniqueFd s(::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW));
  if (!s.valid()) {
    fail("socket(PF_CAN, SOCK_RAW, CAN_RAW): %s (is can-raw loaded?)", std::strerror(errno));
    return {};
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface.c_str(), IFNAMSIZ - 1);
  if (xioctl(s.get(), SIOCGIFFLAGS, &ifr) != 0 || !(ifr.ifr_flags & IFF_UP)) {
    fail("%s is not up", iface.c_str());
    return {};
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(s.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    fail("bind to %s: %s", iface.c_str(), std::strerror(errno));
    return {};
  }
  return s;
}

// kBusDown: the interface went down (the socket stays bound and receives again once it is up).
enum class Received { kFrame, kTimeout, kBusDown, kError };

// Waits up to timeoutMs for one frame; kError comes with the reason on stderr.
inline Received receive(int s, long timeoutMs, can_frame& frame) {
  pollfd p{s, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, static_cast<int>(timeoutMs));
  } while (r < 0 && errno == EINTR && !stopRequested());
  if (r == 0 || stopRequested()) return Received::kTimeout;
  if (r < 0) return fail("poll: %s", std::strerror(errno)), Received::kError;
  ssize_t n = ::read(s, &frame, sizeof frame);
  if (n < 0 && errno == ENETDOWN) return Received::kBusDown;
  if (n != static_cast<ssize_t>(sizeof frame))
    return fail("reading a frame: %s", n < 0 ? std::strerror(errno) : "short read"),
           Received::kError;
  return Received::kFrame;
}

// Follows syclopd's groups on the bus (board/can/README.md): a group starts with its Status
// (base ID) and ends with its Quality (base + 6). Groups sent by the cycle deadline rather than
// for a trigger (Starting, NoFrame) are skipped.
class GroupWatcher {
 public:
  explicit GroupWatcher(canid_t baseId) : baseId_(baseId) {}
  // True when `f` closes a triggered group; reason() is then its Status.Reason.
  bool closes(const can_frame& f) {
    if (f.len != 8) return false;
    if (f.can_id == baseId_) {
      const int r = f.data[2] >> 1;
      reason_ = r == kReasonStarting || r == kReasonNoFrame ? -1 : r;
    }
    return reason_ >= 0 && f.can_id == baseId_ + 6;
  }
  int reason() const { return reason_; }

 private:
  static constexpr int kReasonStarting = 1;
  static constexpr int kReasonNoFrame = 2;
  canid_t baseId_;
  int reason_ = -1;
};

// ---- Phase markers of the fault stage ----------------------------------------------------------
// The stage's programs put one marker frame on the bus before each phase, so that the recorded
// log says, in bus order, what syclopd was shown when it sent each group; check_faults.py judges
// every group by the last marker before it. ID 0x7F0 (outside syclopd's 0x680..0x687), 4 bytes:
// [0] the kind, [1] 0, [2..3] the frame shown (little-endian; 0 when none).
inline constexpr canid_t kMarkerId = 0x7F0;
enum class MarkerKind : std::uint8_t {
  kFrame = 1,    // a recorded frame with its truth; one trigger follows
  kBlank = 2,    // no feed: vivid shows its test pattern; a trigger follows
  kNoise = 3,    // a frame with no scene in it (noise, black); one trigger follows
  kDamaged = 4,  // a recorded frame partly destroyed; valid only if still accurate
  kStorm = 5,    // a recorded frame under a trigger storm
  kBusDown = 6,  // the bus goes down next
  kBusUp = 7,    // the bus is back up
  kUnplug = 8,   // the camera's driver is unbound next
  kReplug = 9,   // the camera's driver is bound again
};

// Sends one marker; false after printing why.
inline bool sendMarker(int s, MarkerKind kind, int frame) {
  can_frame f{};
  f.can_id = kMarkerId;
  f.len = 4;
  f.data[0] = static_cast<std::uint8_t>(kind);
  f.data[2] = static_cast<std::uint8_t>(frame & 0xFF);
  f.data[3] = static_cast<std::uint8_t>((frame >> 8) & 0xFF);
  if (::write(s, &f, sizeof f) == static_cast<ssize_t>(sizeof f)) return true;
  return fail("sending marker %d (frame %d): %s", static_cast<int>(kind), frame,
              std::strerror(errno));
}

// The kind named `name` ("frame", "blank", ...), false if none is.
inline bool markerKindByName(const std::string& name, MarkerKind& kind) {
  static constexpr std::pair<const char*, MarkerKind> kNames[] = {
      {"frame", MarkerKind::kFrame},   {"blank", MarkerKind::kBlank},
      {"noise", MarkerKind::kNoise},   {"damaged", MarkerKind::kDamaged},
      {"storm", MarkerKind::kStorm},   {"bus-down", MarkerKind::kBusDown},
      {"bus-up", MarkerKind::kBusUp},  {"unplug", MarkerKind::kUnplug},
      {"replug", MarkerKind::kReplug},
  };
  for (const auto& [n, k] : kNames) {
    if (name == n) {
      kind = k;
      return true;
    }
  }
  return false;
}

}  // namespace syclop::board
