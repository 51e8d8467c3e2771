// SocketCAN raw sockets for the board programs (can_probe, vivid_feed): one bound to an interface,
// and a bounded wait for one frame. A program that calls stopOnSignals() has its waits end
// (as timeouts) on SIGTERM or SIGINT, so it can finish what it writes.
#pragma once

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>

#include <cstring>
#include <string>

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

enum class Received { kFrame, kTimeout, kError };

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
  if (n != static_cast<ssize_t>(sizeof frame))
    return fail("reading a frame: %s", n < 0 ? std::strerror(errno) : "short read"),
           Received::kError;
  return Received::kFrame;
}

}  // namespace syclop::board
