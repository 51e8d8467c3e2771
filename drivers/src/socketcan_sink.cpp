// SocketCAN sink: a non-blocking raw socket that drops rather than waits, and follows the
// controller through error-passive, bus-off and restart by its error frames and link flags.
#include "syclop/drivers/socketcan_sink.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "fd_util.hpp"

namespace syclop {

namespace {
constexpr int kMaxErrorFramesPerPoll = 64;
}

Result<std::unique_ptr<SocketCanSink>> SocketCanSink::create(const SocketCanOptions& options,
                                                             Log& log, Clock& clock) {
  if (options.interface.empty() || options.interface.size() >= IFNAMSIZ)
    return Error{"can.interface '" + options.interface + "': must be 1 .. " +
                 std::to_string(IFNAMSIZ - 1) + " characters"};
  std::unique_ptr<SocketCanSink> sink(new SocketCanSink(options, log, clock));
  if (!sink->open())
    log.printf(LogLevel::kWarning, "%s: %s; retrying", options.interface.c_str(), sink->error_);
  return sink;
}

SocketCanSink::SocketCanSink(const SocketCanOptions& options, Log& log, Clock& clock)
    : options_(options), log_(log), clock_(clock), backoffNs_(options.backoffMinNs) {}

SocketCanSink::~SocketCanSink() {
  close();
}

void SocketCanSink::fail(const char* what, int err) {
  char msg[120];
  formatError(msg, sizeof msg, what, err);
  std::snprintf(error_, sizeof error_, "%s: %s", options_.interface.c_str(), msg);
  ++counters_.errors;
}

void SocketCanSink::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SocketCanSink::open() {
  close();
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    fail("socket(PF_CAN)", errno);
    return false;
  }
  UniqueFd sock(fd);
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, options_.interface.c_str(), options_.interface.size());
  if (xioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    fail("no such CAN interface", errno);
    return false;
  }
  // We only transmit: no data frames in, but every error class the controller reports.
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0) < 0) {
    fail("CAN_RAW_FILTER", errno);
    return false;
  }
  const can_err_mask_t errMask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF |
                                 CAN_ERR_BUSERROR | CAN_ERR_RESTARTED | CAN_ERR_ACK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errMask, sizeof errMask) < 0) {
    fail("CAN_RAW_ERR_FILTER", errno);
    return false;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    fail("bind", errno);
    return false;
  }
  fd_ = sock.release();
  if (linkRunning()) {
    enter(BusState::kActive, "");
  } else {
    std::snprintf(error_, sizeof error_, "%s: link not up", options_.interface.c_str());
    state_ = BusState::kDown;
  }
  return true;
}

bool SocketCanSink::linkRunning() const {
  if (fd_ < 0) return false;
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, options_.interface.c_str(), options_.interface.size());
  if (xioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) return false;
  // IFF_RUNNING is the carrier: a CAN controller in bus-off drops it until it restarts.
  return (ifr.ifr_flags & IFF_UP) && (ifr.ifr_flags & IFF_RUNNING);
}

void SocketCanSink::enter(BusState state, const char* why) {
  if (state == state_) return;
  const BusState was = state_;
  if (state == BusState::kBusOff) ++counters_.busOffs;
  if (state == BusState::kActive || state == BusState::kPassive) {
    if ((was == BusState::kBusOff || was == BusState::kDown) && everUp_) {
      recovered_ = true;
      ++counters_.recoveries;
    }
    everUp_ = true;
    backoffNs_ = options_.backoffMinNs;
  }
  if (why[0]) std::snprintf(error_, sizeof error_, "%s: %s", options_.interface.c_str(), why);
  state_ = state;
}

void SocketCanSink::readErrors() {
  for (int i = 0; i < kMaxErrorFramesPerPoll; ++i) {
    can_frame cf{};
    const ssize_t n = ::recv(fd_, &cf, sizeof cf, MSG_DONTWAIT);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) fail("recv", errno);
      return;
    }
    if (n != ssize_t(sizeof cf) || !(cf.can_id & CAN_ERR_FLAG)) continue;
    ++counters_.errorFrames;
    if (cf.can_id & CAN_ERR_BUSOFF) {
      enter(BusState::kBusOff, "bus-off");
    } else if (cf.can_id & CAN_ERR_RESTARTED) {
      enter(BusState::kActive, "controller restarted");
    } else if (cf.can_id & CAN_ERR_CRTL) {
      const std::uint8_t c = cf.data[1];
      if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING |
               CAN_ERR_CRTL_TX_WARNING))
        enter(BusState::kPassive, "error-passive / warning");
      else if (c & CAN_ERR_CRTL_ACTIVE)
        enter(BusState::kActive, "error-active");
    }
  }
}

void SocketCanSink::poll(MonoNs now) {
  if (fd_ < 0) {
    if (now < retryAt_) return;
    if (!open()) {
      retryAt_ = now + backoffNs_;
      backoffNs_ = std::min(backoffNs_ * 2, options_.backoffMaxNs);
      return;
    }
  }
  readErrors();
  if ((state_ == BusState::kBusOff || state_ == BusState::kDown) &&
      now - lastLinkCheck_ >= options_.linkCheckNs) {
    lastLinkCheck_ = now;
    if (linkRunning()) enter(BusState::kActive, "link running again");
  }
}

SendResult SocketCanSink::send(std::span<const CanFrame> frames) {
  SendResult r;
  const bool usable = fd_ >= 0 && (state_ == BusState::kActive || state_ == BusState::kPassive);
  for (std::size_t i = 0; usable && i < frames.size(); ++i) {
    can_frame cf{};
    cf.can_id = frames[i].id;  // the same flag bits (can_frame.hpp)
    cf.len = frames[i].len > CAN_MAX_DLEN ? CAN_MAX_DLEN : frames[i].len;
    std::memcpy(cf.data, frames[i].data, cf.len);
    const ssize_t n = ::write(fd_, &cf, sizeof cf);
    if (n == ssize_t(sizeof cf)) {
      ++r.sent;
      continue;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == ENOBUFS || err == EAGAIN || err == EWOULDBLOCK) break;  // queue full: drop rest
    if (err == ENETDOWN || err == ENXIO || err == ENODEV) {
      fail("interface went down", err);
      enter(BusState::kDown, "down");
      if (err != ENETDOWN) close();  // gone: reopen by name later
    } else {
      fail("write", err);
    }
    break;
  }
  r.dropped = int(frames.size()) - r.sent;
  counters_.sent += std::uint64_t(r.sent);
  counters_.dropped += std::uint64_t(r.dropped);
  return r;
}

bool SocketCanSink::takeRecovered() {
  const bool r = recovered_;
  recovered_ = false;
  return r;
}

}  // namespace syclop
