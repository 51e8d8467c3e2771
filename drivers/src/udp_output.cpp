// UDP pose stream: a datagram socket opened at start-up, one sendto(2) per report with
// MSG_DONTWAIT, the JSON line formatted into a member buffer (no heap in the loop).
#include "syclop/drivers/udp_output.hpp"

#include <arpa/inet.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "fd_util.hpp"
#include "syclop/drivers/ip_address.hpp"

namespace syclop {

Result<std::unique_ptr<UdpOutput>> UdpOutput::create(const UdpOutputOptions& options, Log& log) {
  sockaddr_storage address;
  socklen_t length = 0;
  if (!parseIpAddress(options.address, options.port, &address, &length))
    return Error{"output.udp.address '" + options.address +
                 "': must be a numeric IPv4 or IPv6 address"};
  if (options.port == 0) return Error{"output.udp.port 0: must be 1 .. 65535"};
  const int fd = ::socket(address.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    char message[160];
    const int err = errno;
    formatError(message, sizeof message, "socket", err);
    // The packaged unit shuts IP unless its drop-in for this stream is installed.
    const char* hint = err == EAFNOSUPPORT
                           ? " (syclopd.service allows no IP socket without its drop-in "
                             "udp-output.conf: board/README.md, \"UDP pose stream\")"
                           : "";
    return Error{"output.udp: " + std::string(message) + hint};
  }
  std::unique_ptr<UdpOutput> output(new UdpOutput(fd, address, length, log));
  if (address.ss_family == AF_INET6)
    std::snprintf(output->destination_, sizeof output->destination_, "[%s]:%u",
                  options.address.c_str(), unsigned(options.port));
  else
    std::snprintf(output->destination_, sizeof output->destination_, "%s:%u",
                  options.address.c_str(), unsigned(options.port));
  log.printf(LogLevel::kNotice, "output: UDP JSON lines to %s", output->destination_);
  return output;
}

UdpOutput::UdpOutput(int fd, const sockaddr_storage& address, socklen_t length, Log& log)
    : fd_(fd), address_(address), addressLength_(length), log_(log) {}

UdpOutput::~UdpOutput() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpOutput::publish(const PoseReport& report) {
  const std::size_t length = formatPoseJson(report, reportSeq_, line_);
  ++reportSeq_;
  if (length == 0) {
    // Cannot happen within kPoseJsonMax (tested with extreme values); never send a cut line.
    ++counters_.dropped;
    ++counters_.errors;
    return;
  }
  ssize_t sent = -1;
  do {
    sent = ::sendto(fd_, line_.data(), length, MSG_DONTWAIT | MSG_NOSIGNAL,
                    reinterpret_cast<const sockaddr*>(&address_), addressLength_);
  } while (sent < 0 && errno == EINTR);
  if (sent == ssize_t(length)) {
    ++counters_.sent;
    if (failing_) {
      log_.printf(LogLevel::kNotice, "UDP %s: sending again", destination_);
      failing_ = false;
    }
    return;
  }
  ++counters_.dropped;
  const int err = sent < 0 ? errno : EMSGSIZE;
  if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) return;  // full: drop, not an error
  ++counters_.errors;
  if (!failing_) {
    formatError(error_, sizeof error_, "sendto", err);
    log_.printf(LogLevel::kWarning, "UDP %s: %s; datagrams dropped until it works", destination_,
                error_);
    failing_ = true;
  }
}

void UdpOutput::formatState(char* out, std::size_t size) const {
  std::snprintf(out, size, "udp %s %s", destination_, failing_ ? "failing" : "ok");
}

void UdpOutput::report(Log& log) const {
  log.printf(LogLevel::kInfo,
             "UDP %s: %" PRIu64 " sent, %" PRIu64 " dropped, %" PRIu64 " errors%s%s", destination_,
             counters_.sent, counters_.dropped, counters_.errors, error_[0] ? "; last: " : "",
             error_);
}

}  // namespace syclop
