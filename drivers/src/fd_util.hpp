// Small RAII and errno helpers shared by the drivers.
#pragma once

#include <cstddef>

namespace syclop {

// An owned file descriptor: closed on destruction, movable, never copied.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) reset(o.release());
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

// ioctl retried on EINTR; returns -1 with errno set on failure.
int xioctl(int fd, unsigned long request, void* arg);

// "<what>: <strerror(err)>" into `out` without heap (for error_ members).
void formatError(char* out, std::size_t size, const char* what, int err);

// Milliseconds from now to `deadline` for poll(): 0 when passed, rounded up, capped at 1 h.
int pollTimeoutMs(long long nowNs, long long deadlineNs);

}  // namespace syclop
