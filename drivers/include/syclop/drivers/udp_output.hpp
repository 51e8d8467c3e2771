// The pose output for a navigation computer: one UDP datagram per report, each one JSON line
// (hal/pose_json.hpp; fields in board/README.md), sent without blocking from the loop.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_json.hpp"
#include "syclop/hal/pose_output.hpp"

namespace syclop {

struct UdpOutputOptions {
  std::string address;     // numeric IPv4 or IPv6 address (no name lookup at start-up)
  std::uint16_t port = 0;  // 1 .. 65535
};

struct UdpOutputCounters {
  std::uint64_t sent = 0;     // datagrams the kernel took
  std::uint64_t dropped = 0;  // datagrams not sent (socket buffer full, network down, ...)
  std::uint64_t errors = 0;   // failed sends other than a full buffer
};

// Unconnected and non-blocking: the receiver need not be up, a network that is not there yet
// (at boot) or goes away only drops datagrams, counted, and the first failure and the first
// success after it are logged. Never fatal: a network comes back.
class UdpOutput final : public PoseOutput {
 public:
  static Result<std::unique_ptr<UdpOutput>> create(const UdpOutputOptions& options, Log& log);
  ~UdpOutput() override;
  UdpOutput(const UdpOutput&) = delete;
  UdpOutput& operator=(const UdpOutput&) = delete;

  void publish(const PoseReport& report) override;
  void poll(MonoNs) override {}  // datagrams need no housekeeping
  void formatState(char* out, std::size_t size) const override;
  void report(Log& log) const override;
  const char* fatalError() const override { return ""; }

  UdpOutputCounters counters() const { return counters_; }
  // "127.0.0.1:5005", "[fd00::20]:5005": how logs and status lines name the destination.
  const char* destination() const { return destination_; }

 private:
  UdpOutput(int fd, const sockaddr_storage& address, socklen_t length, Log& log);

  int fd_;
  sockaddr_storage address_;
  socklen_t addressLength_;
  Log& log_;
  std::uint64_t reportSeq_ = 0;
  bool failing_ = false;
  UdpOutputCounters counters_;
  char destination_[64] = {};
  char error_[160] = {};
  std::array<char, kPoseJsonMax> line_{};
};

}  // namespace syclop
