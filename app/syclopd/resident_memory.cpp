// VmRSS and VmHWM from /proc/self/status with open/read and strtol: no stdio, no allocation.
#include "resident_memory.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace syclop {

namespace {

// The value of "Name:   1234 kB" in `text`, or -1.
long field(const char* text, const char* name) {
  const char* at = std::strstr(text, name);
  if (at == nullptr) return -1;
  char* end = nullptr;
  const long value = std::strtol(at + std::strlen(name), &end, 10);
  return end == at + std::strlen(name) ? -1 : value;
}

}  // namespace

ResidentMemory readResidentMemory() {
  ResidentMemory memory;
  // The file is about 1.5 KB (Linux 6); VmRSS and VmHWM come in its first half.
  char text[4096];
  const int fd = ::open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return memory;
  std::size_t size = 0;
  while (size < sizeof text - 1) {
    const ssize_t n = ::read(fd, text + size, sizeof text - 1 - size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    size += std::size_t(n);
  }
  ::close(fd);
  text[size] = '\0';
  memory.residentKiB = field(text, "\nVmRSS:");
  memory.peakKiB = field(text, "\nVmHWM:");
  return memory;
}

}  // namespace syclop
