// Helpers shared by the board probes: an owning file descriptor, ioctl that retries on EINTR,
// "--key value" options, and the console markers (@@...) that tests/emulated-board/board.py reads.
#pragma once

#include <unistd.h>

#include <sys/ioctl.h>
#include <cerrno>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <string_view>
#include <utility>

namespace syclop::board {

// Owns one file descriptor; closes it when it goes out of scope.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

// ioctl, retried when a signal interrupts it; returns what ioctl returns (errno set on -1).
template <typename T>
int xioctl(int fd, unsigned long request, T* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

// Prints "<probe>: <message>" on stderr and returns false, so that `return fail(...)` reads as
// the failure it reports. Messages say what was expected and what the kernel answered.
inline bool fail(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline bool fail(const char* fmt, ...) {
  std::va_list ap;
  va_start(ap, fmt);
  std::fputs("probe: ", stderr);
  std::vfprintf(stderr, fmt, ap);
  std::fputc('\n', stderr);
  va_end(ap);
  return false;
}

// One marker line for the host, flushed at once: the host acts on it while the probe waits.
inline void marker(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline void marker(const char* fmt, ...) {
  std::va_list ap;
  va_start(ap, fmt);
  std::fputs("@@", stdout);
  std::vfprintf(stdout, fmt, ap);
  std::fputc('\n', stdout);
  std::fflush(stdout);
  va_end(ap);
}

// CLOCK_MONOTONIC in nanoseconds: the clock of GPIO edge timestamps.
inline std::int64_t monotonicNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// "--key value" options; a key given without a value, or a number that does not parse, is an
// error the caller reports through ok().
class Options {
 public:
  Options(int argc, char** argv, int first) : argc_(argc), argv_(argv), first_(first) {}

  std::string text(std::string_view key, std::string fallback) {
    const char* v = find(key);
    return v ? std::string(v) : std::move(fallback);
  }
  long number(std::string_view key, long fallback) {
    const char* v = find(key);
    if (!v) return fallback;
    char* end = nullptr;
    errno = 0;
    long n = std::strtol(v, &end, 0);
    if (errno != 0 || end == v || *end != '\0') {
      bad_ = std::string(key) + " '" + v + "' is not a number";
      return fallback;
    }
    return n;
  }
  // False (after printing why) when an option was malformed or unknown to `known`.
  bool ok(std::initializer_list<std::string_view> known) const {
    for (int i = first_; i < argc_; i += 2) {
      bool found = false;
      for (auto k : known) found = found || k == argv_[i];
      if (!found) return fail("unknown option '%s'", argv_[i]);
      if (i + 1 >= argc_) return fail("option '%s' needs a value", argv_[i]);
    }
    return bad_.empty() || fail("%s", bad_.c_str());
  }

 private:
  const char* find(std::string_view key) const {
    for (int i = first_; i + 1 < argc_; i += 2)
      if (key == argv_[i]) return argv_[i + 1];
    return nullptr;
  }

  int argc_;
  char** argv_;
  int first_;
  std::string bad_;
};

}  // namespace syclop::board
