// The candump-log CAN sink: one write(2) per group of lines, wall-clock stamps like candump's.
#include "syclop/hal/candump_sink.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "syclop/can/candump_log.hpp"

namespace syclop {

Result<std::unique_ptr<CandumpSink>> CandumpSink::create(const std::string& path,
                                                         const std::string& interface) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{path + ": cannot create CAN log: " + std::strerror(errno)};
  return fromFd(fd, interface, path);
}

Status CandumpSink::checkTarget(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      return Error{path + ": cannot create CAN log: " + std::strerror(EISDIR)};
    if (::access(path.c_str(), W_OK) != 0)
      return Error{path + ": cannot create CAN log: " + std::strerror(errno)};
    return Ok{};
  }
  if (errno != ENOENT) return Error{path + ": cannot create CAN log: " + std::strerror(errno)};
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::string dir = folder.empty() ? "." : folder.string();
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return Error{path + ": cannot create CAN log: " + std::strerror(errno)};
  return Ok{};
}

Result<std::unique_ptr<CandumpSink>> CandumpSink::fromFd(int fd, const std::string& interface,
                                                         const std::string& name) {
  CanFrame probe;
  char line[kCandumpLineMax];
  if (formatCandumpLine(0, interface, probe, line) == 0) {
    ::close(fd);
    return Error{"CAN log: interface name '" + interface + "' cannot be written in a candump log"};
  }
  return std::unique_ptr<CandumpSink>(new CandumpSink(fd, interface, name));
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
    std::size_t used = 0;
    std::size_t batch = 0;
    for (; batch < kBatch && i + batch < frames.size(); ++batch) {
      const std::size_t n = formatCandumpLine(us, interface_, frames[i + batch],
                                              std::span<char>(buffer + used, kCandumpLineMax));
      if (n == 0) break;  // an unwritable frame (bad ID): stop here, counted as dropped below
      used += n;
      buffer[used++] = '\n';
    }
    std::size_t done = 0;
    int writeError = 0;
    while (done < used) {
      const ssize_t w = ::write(fd_, buffer + done, used - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        writeError = w < 0 ? errno : EIO;
        break;
      }
      done += std::size_t(w);
    }
    if (done < used) {
      ++counters_.errors;
      char reason[120];
      // strerror_r (GNU) returns the message, maybe not in `reason`; no allocation either way.
      if (fatal_[0] == '\0')
        std::snprintf(fatal_, sizeof fatal_, "%s: cannot write the CAN log: %s", name_.c_str(),
                      strerror_r(writeError, reason, sizeof reason));
      lastError_ = fatal_;
      break;
    }
    if (batch == 0) {
      ++counters_.errors;
      lastError_ = "frame cannot be written in the candump format";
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
