// Log formatting into a fixed buffer, and the stderr log (journald reads the "<N>" prefixes).
#include "syclop/hal/log.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace syclop {

void Log::printf(LogLevel level, const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  vprintf(level, format, args);
  va_end(args);
}

void Log::vprintf(LogLevel level, const char* format, std::va_list args) {
  char line[kLineMax];
  std::vsnprintf(line, sizeof line, format, args);
  write(level, line);
}

namespace {

const char* levelWord(LogLevel level) {
  switch (level) {
    case LogLevel::kError:
      return "error";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kNotice:
      return "notice";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kDebug:
      return "debug";
  }
  return "?";
}

}  // namespace

void StderrLog::write(LogLevel level, const char* text) {
  char line[kLineMax + 64];
  int n = journal_ ? std::snprintf(line, sizeof line, "<%d>%s\n", int(level), text)
                   : std::snprintf(line, sizeof line, "%s: %s: %s\n", tag_, levelWord(level), text);
  if (n < 0) return;
  if (n >= int(sizeof line)) {
    n = int(sizeof line) - 1;
    line[n - 1] = '\n';
  }
  // One write per line, so lines from a signal report and the loop never interleave mid-line.
  [[maybe_unused]] const ssize_t w = ::write(STDERR_FILENO, line, size_t(n));
}

}  // namespace syclop
