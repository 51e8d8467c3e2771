// The candump-log CAN sink: one write(2) per group of lines, wall-clock stamps like candump's.
#include "syclop/hal/candump_sink.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "syclop/hal/candump_log.hpp"

namespace syclop {

Result<std::unique_ptr<CandumpSink>> CandumpSink::create(const std::string& path,
                                                         const std::string& interface) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{path + ": cannot create CAN log: " + std::strerror(errno)};
  return fromFd(fd, interface);
}

Result<std::unique_ptr<CandumpSink>> CandumpSink::fromFd(int fd, const std::string& interface) {
  CanFrame probe;
  char line[kCandumpLineMax];
  if (formatCandumpLine(0, interface, probe, line) == 0) {
    ::close(fd);
    return Error{"CAN log: interface name '" + interface + "' cannot be written in a candump log"};
  }
  return std::unique_ptr<CandumpSink>(new CandumpSink(fd, interface));
}

CandumpSink::~CandumpSink() {
  if (fd_ >= 0) ::close(fd_);
}

SendResult CandumpSink::send(std::span<const CanFrame> frames) {
  // A group's lines go out in one write so a reader never sees half a group; 8 lines fit.
  constexpr std::size_t kBatch = 8;
  char buffer[kBatch * (kCandumpLineMax + 1)];
  SendResult result;
  std::size_t i = 0;
  while (i < frames.size()) {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    const std::uint64_t us = std::uint64_t(ts.tv_sec) * 1000000u + std::uint64_t(ts.tv_nsec / 1000);
    std::size_t used = 0, batch = 0;
    for (; batch < kBatch && i + batch < frames.size(); ++batch) {
      const std::size_t n = formatCandumpLine(us, interface_, frames[i + batch],
                                              std::span<char>(buffer + used, kCandumpLineMax));
      if (n == 0) break;  // an unwritable frame (bad ID): stop here, counted as dropped below
      used += n;
      buffer[used++] = '\n';
    }
    std::size_t done = 0;
    while (done < used) {
      const ssize_t w = ::write(fd_, buffer + done, used - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) break;
      done += std::size_t(w);
    }
    if (batch == 0 || done < used) {
      ++counters_.errors;
      lastError_ =
          batch == 0 ? "frame cannot be written in the candump format" : std::strerror(errno);
      break;
    }
    i += batch;
    result.sent += int(batch);
  }
  result.dropped = int(frames.size()) - result.sent;
  counters_.sent += std::uint64_t(result.sent);
  counters_.dropped += std::uint64_t(result.dropped);
  return result;
}

}  // namespace syclop
