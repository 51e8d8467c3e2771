// RAII descriptor and errno helpers for the drivers.
#include "fd_util.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace syclop {

void UniqueFd::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

void formatError(char* out, std::size_t size, const char* what, int err) {
  char buf[96];
  // strerror_r (GNU) returns the message, maybe not in buf; no allocation either way.
  const char* msg = err ? strerror_r(err, buf, sizeof buf) : "";
  std::snprintf(out, size, "%s%s%s", what, err ? ": " : "", msg);
}

int pollTimeoutMs(long long nowNs, long long deadlineNs) {
  if (deadlineNs <= nowNs) return 0;
  const long long ms = (deadlineNs - nowNs + 999999) / 1000000;
  return ms > 3600000 ? 3600000 : int(ms);
}

}  // namespace syclop
