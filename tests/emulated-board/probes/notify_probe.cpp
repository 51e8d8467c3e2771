// systemd's side of sd_notify for the emulated board, which has no systemd: listens on the
// datagram socket a service manager would pass in NOTIFY_SOCKET, and judges the watchdog the way
// systemd would with WatchdogSec= (it would kill the service when no WATCHDOG=1 arrives within
// the interval). syclopd is started with NOTIFY_SOCKET=PATH and WATCHDOG_USEC, so its real
// sd_notify calls are what this hears.
//
// Usage: notify_probe --socket PATH [--watchdog-ms 2000] [--timeout-s 900]
//   Runs until SIGTERM (or the timeout), then prints what it heard and the @@METRIC lines
//   notify_ready, notify_watchdog_kicks, notify_watchdog_max_gap_ms, notify_stopping; exit 0
//   when READY=1 came and no gap between two kicks (or READY=1 and the first kick) exceeded
//   --watchdog-ms; 1 otherwise.
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>

#include "can_raw.hpp"  // stopOnSignals
#include "probe_util.hpp"

namespace syclop::board {
namespace {

bool listen(const std::string& path, long watchdogMs, long timeoutS) {
  UniqueFd s(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!s.valid()) return fail("socket(AF_UNIX, SOCK_DGRAM): %s", std::strerror(errno));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) return fail("socket path %s is too long", path.c_str());
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  ::unlink(path.c_str());
  if (::bind(s.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
    return fail("bind %s: %s", path.c_str(), std::strerror(errno));
  const std::int64_t deadline = monotonicNs() + timeoutS * 1'000'000'000;
  std::int64_t ready = 0;
  std::int64_t last = 0;  // the last READY=1 or WATCHDOG=1
  std::int64_t maxGap = 0;
  long kicks = 0;
  long lateKicks = 0;
  bool stopping = false;
  std::string status;
  while (!stopRequested()) {
    const std::int64_t left = deadline - monotonicNs();
    if (left <= 0) break;
    pollfd p{s.get(), POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left / 1'000'000 + 1, 1000))) <= 0)
      continue;
    char buf[4096];
    const ssize_t n = ::recv(s.get(), buf, sizeof buf - 1, 0);
    if (n <= 0) continue;
    const std::int64_t now = monotonicNs();
    std::string_view message(buf, static_cast<std::size_t>(n));
    // One datagram holds newline-separated assignments.
    while (!message.empty()) {
      const std::size_t end = std::min(message.find('\n'), message.size());
      const std::string_view line = message.substr(0, end);
      message.remove_prefix(std::min(end + 1, message.size()));
      if (line == "READY=1" && ready == 0) {
        ready = now;
        last = now;
      } else if (line == "WATCHDOG=1") {
        if (last != 0) {
          maxGap = std::max(maxGap, now - last);
          if (now - last > watchdogMs * 1'000'000) ++lateKicks;
        }
        last = now;
        ++kicks;
      } else if (line == "STOPPING=1") {
        stopping = true;
      } else if (line.substr(0, 7) == "STATUS=") {
        status = std::string(line.substr(7));
      }
    }
  }
  ::unlink(path.c_str());
  const double maxGapMs = double(maxGap) / 1e6;
  std::printf(
      "notify: READY=1 %s, %ld watchdog kicks, longest gap %.1f ms (limit %ld ms), %ld "
      "late, STOPPING=1 %s; last status: %s\n",
      ready ? "heard" : "never heard", kicks, maxGapMs, watchdogMs, lateKicks,
      stopping ? "heard" : "not heard", status.c_str());
  marker("METRIC notify_ready=%d", ready != 0 ? 1 : 0);
  marker("METRIC notify_watchdog_kicks=%ld", kicks);
  marker("METRIC notify_watchdog_max_gap_ms=%.1f", maxGapMs);
  marker("METRIC notify_stopping=%d", stopping ? 1 : 0);
  if (ready == 0) return fail("no READY=1 on %s", path.c_str());
  if (lateKicks > 0)
    return fail(
        "%ld watchdog kicks came later than %ld ms (the longest after %.1f ms): systemd "
        "would have killed the service",
        lateKicks, watchdogMs, maxGapMs);
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  syclop::board::stopOnSignals();
  syclop::board::Options opt(argc, argv, 1);
  const std::string path = opt.text("--socket", "");
  const long watchdogMs = opt.number("--watchdog-ms", 2000);
  const long timeoutS = opt.number("--timeout-s", 900);
  if (!opt.ok({"--socket", "--watchdog-ms", "--timeout-s"})) return 2;
  if (path.empty() || watchdogMs <= 0 || timeoutS <= 0)
    return syclop::board::fail("--socket PATH is required; --watchdog-ms and --timeout-s > 0"), 2;
  return syclop::board::listen(path, watchdogMs, timeoutS) ? 0 : 1;
}
