// The firmware's log: one line per event, written without heap so the loop may log a fault.
#pragma once

#include <cstdarg>
#include <cstdint>

namespace syclop {

// The syslog / sd-daemon severities the journal understands ("<3>" ... "<7>" prefixes).
enum class LogLevel : std::uint8_t { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

class Log {
 public:
  virtual ~Log() = default;

  // One line of text, without newline; `line` is only borrowed for the call. Must not block for
  // long and must not allocate: the loop calls it on faults.
  virtual void write(LogLevel level, const char* line) = 0;

  // printf-style formatting into a fixed buffer (lines longer than kLineMax are cut).
  void printf(LogLevel level, const char* format, ...) __attribute__((format(printf, 3, 4)));
  void vprintf(LogLevel level, const char* format, std::va_list args);

  static constexpr int kLineMax = 480;
};

// stderr, one write(2) per line. With `journalPrefixes` each line starts with the sd-daemon
// "<N>" level, which journald turns into the entry's priority (syclopd under systemd); without,
// a level word (a terminal).
class StderrLog final : public Log {
 public:
  explicit StderrLog(bool journalPrefixes, const char* tag = "syclopd")
      : journal_(journalPrefixes), tag_(tag) {}
  void write(LogLevel level, const char* line) override;

 private:
  bool journal_;
  const char* tag_;
};

// Drops everything; counts lines per level (for tests and for a board with no log).
class NullLog final : public Log {
 public:
  void write(LogLevel level, const char*) override { ++lines_[static_cast<int>(level) & 7]; }
  long lines(LogLevel level) const { return lines_[static_cast<int>(level) & 7]; }

 private:
  long lines_[8] = {};
};

}  // namespace syclop
