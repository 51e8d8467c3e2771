// Board probe of the trigger path: edge events of one GPIO line through the kernel's GPIO v2
// character-device uAPI (linux/gpio.h), the interface libgpiod v2 wraps.
//
// Usage: gpio_edge_probe [--chip /dev/gpiochip0] [--line 3] [--pulses 3] [--timeout-s 10]
// For each pulse it prints "@@TRIGGER-WAIT <n>" (the host then sends QMP system_powerdown, which
// makes QEMU's virt board pulse PL061 line 3) and waits for a rising then a falling edge.
// Exit 0 when every pulse came as exactly that pair; 1 with the reason on stderr otherwise.
#include <fcntl.h>
#include <linux/gpio.h>
#include <poll.h>

#include <cstdint>
#include <cstring>

#include "probe_util.hpp"

namespace syclop::board {
namespace {

// Waits up to timeoutMs for one edge event of `request`.
bool readEvent(int request, long timeoutMs, gpio_v2_line_event& event) {
  pollfd p{request, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, static_cast<int>(timeoutMs));
  } while (r < 0 && errno == EINTR);
  if (r < 0) return fail("poll: %s", std::strerror(errno));
  if (r == 0) return false;
  ssize_t n = ::read(request, &event, sizeof event);
  if (n != static_cast<ssize_t>(sizeof event))
    return fail("reading an edge event: %s", n < 0 ? std::strerror(errno) : "short read");
  return true;
}

bool run(const std::string& chipPath, unsigned line, long pulses, long timeoutS) {
  UniqueFd chip(::open(chipPath.c_str(), O_RDWR | O_CLOEXEC));
  if (!chip.valid()) return fail("cannot open %s: %s", chipPath.c_str(), std::strerror(errno));
  gpiochip_info info{};
  if (xioctl(chip.get(), GPIO_GET_CHIPINFO_IOCTL, &info) != 0)
    return fail("GPIO_GET_CHIPINFO_IOCTL on %s: %s", chipPath.c_str(), std::strerror(errno));
  std::printf("gpio: %s is '%s' (%s), %u lines\n", chipPath.c_str(), info.name, info.label,
              info.lines);
  if (line >= info.lines) return fail("%s has no line %u", chipPath.c_str(), line);

  gpio_v2_line_info li{};
  li.offset = line;
  if (xioctl(chip.get(), GPIO_V2_GET_LINEINFO_IOCTL, &li) != 0)
    return fail("GPIO_V2_GET_LINEINFO_IOCTL %u: %s", line, std::strerror(errno));
  if (li.flags & GPIO_V2_LINE_FLAG_USED)
    return fail("line %u is held by '%s' (on the virt board, gpio_keys must not be loaded)", line,
                li.consumer);

  gpio_v2_line_request req{};
  req.offsets[0] = line;
  req.num_lines = 1;
  std::strncpy(req.consumer, "syclop-gpio-probe", sizeof req.consumer - 1);
  req.config.flags =
      GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING;
  req.event_buffer_size = 16;
  if (xioctl(chip.get(), GPIO_V2_GET_LINE_IOCTL, &req) != 0)
    return fail("requesting edge events of line %u: %s", line, std::strerror(errno));
  UniqueFd request(req.fd);

  gpio_v2_line_values values{0, 1};
  if (xioctl(request.get(), GPIO_V2_LINE_GET_VALUES_IOCTL, &values) != 0)
    return fail("GPIO_V2_LINE_GET_VALUES_IOCTL: %s", std::strerror(errno));
  if (values.bits & 1) return fail("line %u is high before any trigger", line);

  std::uint32_t lastSeqno = 0;
  for (long n = 1; n <= pulses; ++n) {
    marker("TRIGGER-WAIT %ld", n);
    gpio_v2_line_event rise{};
    gpio_v2_line_event fall{};
    if (!readEvent(request.get(), timeoutS * 1000, rise))
      return fail("pulse %ld: no edge within %ld s of the trigger", n, timeoutS);
    if (rise.id != GPIO_V2_LINE_EVENT_RISING_EDGE)
      return fail("pulse %ld: first edge is falling, not rising", n);
    if (!readEvent(request.get(), timeoutS * 1000, fall))
      return fail("pulse %ld: the line rose but did not fall within %ld s", n, timeoutS);
    if (fall.id != GPIO_V2_LINE_EVENT_FALLING_EDGE)
      return fail("pulse %ld: two rising edges in a row", n);
    if (rise.line_seqno != lastSeqno + 1 || fall.line_seqno != lastSeqno + 2)
      return fail("pulse %ld: event sequence numbers %u, %u after %u (events lost)", n,
                  rise.line_seqno, fall.line_seqno, lastSeqno);
    lastSeqno = fall.line_seqno;
    double widthMs = static_cast<double>(fall.timestamp_ns - rise.timestamp_ns) / 1e6;
    std::printf("gpio: pulse %ld on line %u: rising then falling edge, %.1f ms apart\n", n, line,
                widthMs);
    marker("METRIC gpio_pulse_ms=%.1f", widthMs);
  }
  gpio_v2_line_event extra{};
  if (readEvent(request.get(), 200, extra))
    return fail("an edge more than the %ld pulses asked for", pulses);
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  syclop::board::Options opt(argc, argv, 1);
  std::string chip = opt.text("--chip", "/dev/gpiochip0");
  long line = opt.number("--line", 3);
  long pulses = opt.number("--pulses", 3);
  long timeoutS = opt.number("--timeout-s", 10);
  if (!opt.ok({"--chip", "--line", "--pulses", "--timeout-s"})) return 2;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  return syclop::board::run(chip, static_cast<unsigned>(line), pulses, timeoutS) ? 0 : 1;
}
