// Board probe and recorder of the CAN bus through SocketCAN raw sockets (vcan0 on the board).
//
// Usage: can_probe selftest [--iface vcan0] [--frames 16]
//          sends frames of every kind syclopd's protocol can meet (standard and extended IDs,
//          0..8 data bytes, a remote frame) on one socket and checks each arrives unchanged on
//          another; exit 0 when all did.
//        can_probe record --out FILE [--iface vcan0] [--count N] [--timeout-s 30]
//          writes every frame seen on the bus to FILE in candump -l format until N frames
//          (0: no limit) or the timeout; exit 0 when N frames were recorded (or, with no limit,
//          on the timeout or SIGTERM), 1 otherwise. The interface going down and up again
//          (the fault stage's bus-off) does not end the recording.
//        can_probe mark --kind KIND [--frame N] [--iface vcan0]
//          puts one phase marker of the fault stage on the bus (can_raw.hpp names the kinds).
//        can_probe await [--trigger NAME] [--count 1] [--base 0x680] [--timeout-s 30]
//                        [--iface vcan0]
//          waits until syclopd has sent N triggered groups (Status not Starting or NoFrame, then
//          Quality); with --trigger, asks the host for trigger NAME (@@TRIGGER-WAIT) once it
//          listens. Exit 0 when the groups came, 1 on the timeout.
#include <sys/time.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "can_raw.hpp"
#include "probe_util.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/frame.hpp"

namespace syclop::board {
namespace {

// Frame k of the self-test: IDs, lengths and payloads all vary with k.
can_frame testFrame(int k) {
  can_frame f{};
  if (k % 3 == 0) {
    f.can_id = (0x18DA00F1u + static_cast<unsigned>(k)) | CAN_EFF_FLAG;
  } else {
    f.can_id = 0x680u + static_cast<unsigned>(k % 8);
  }
  f.len = static_cast<std::uint8_t>(k % 9);
  if (k == 5) {
    f.can_id |= CAN_RTR_FLAG;
    return f;
  }
  for (int i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(k * 17 + i * 29);
  return f;
}

bool selftest(const std::string& iface, long frames) {
  UniqueFd rx = openRaw(iface);
  UniqueFd tx = openRaw(iface);
  if (!rx.valid() || !tx.valid()) return false;
  for (int k = 0; k < frames; ++k) {
    can_frame sent = testFrame(k);
    if (::write(tx.get(), &sent, sizeof sent) != static_cast<ssize_t>(sizeof sent))
      return fail("sending frame %d on %s: %s", k, iface.c_str(), std::strerror(errno));
    can_frame got{};
    if (receive(rx.get(), 2000, got) != Received::kFrame)
      return fail("frame %d (ID 0x%X) sent on %s never arrived", k, sent.can_id, iface.c_str());
    bool rtr = sent.can_id & CAN_RTR_FLAG;
    if (got.can_id != sent.can_id || got.len != sent.len ||
        (!rtr && std::memcmp(got.data, sent.data, sent.len) != 0))
      return fail("frame %d: sent ID 0x%X len %u, received ID 0x%X len %u (or other data)", k,
                  sent.can_id, sent.len, got.can_id, got.len);
  }
  std::printf("can: %ld frames sent and received unchanged on %s\n", frames, iface.c_str());
  marker("METRIC can_frames=%ld", frames);
  return true;
}

bool record(const std::string& iface, const std::string& out, long count, long timeoutS) {
  UniqueFd s = openRaw(iface);
  if (!s.valid()) return false;
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (!f) return fail("cannot write %s: %s", out.c_str(), std::strerror(errno));
  marker("RECORDING %s", iface.c_str());
  const std::int64_t deadline = monotonicNs() + timeoutS * 1'000'000'000;
  long recorded = 0;
  bool ok = true;
  while (count == 0 || recorded < count) {
    const std::int64_t left = deadline - monotonicNs();
    can_frame frame{};
    Received r = left > 0 ? receive(s.get(), left / 1'000'000 + 1, frame) : Received::kTimeout;
    if (r == Received::kError) {
      ok = false;
      break;
    }
    if (r == Received::kBusDown) {
      std::printf("can: %s went down; recording goes on\n", iface.c_str());
      continue;
    }
    if (r == Received::kTimeout) {
      // poll's rounding can wake it early; a stop request ends the recording like the timeout.
      if (!stopRequested() && monotonicNs() < deadline) continue;
      ok = count == 0 || fail("%ld of %ld frames recorded in %ld s", recorded, count, timeoutS);
      break;
    }
    timeval tv{};
    ::gettimeofday(&tv, nullptr);
    CanFrame cf;
    cf.id = frame.can_id;
    cf.len = frame.len;
    std::memcpy(cf.data, frame.data, sizeof cf.data);
    char line[kCandumpLineMax + 1];
    std::uint64_t us = std::uint64_t(tv.tv_sec) * 1'000'000 + std::uint64_t(tv.tv_usec);
    std::size_t n = formatCandumpLine(us, iface, cf, line);
    if (n == 0) {
      ok = fail("frame ID 0x%X cannot be written in candump format", frame.can_id);
      break;
    }
    std::fprintf(f, "%.*s\n", static_cast<int>(n), line);
    std::fflush(f);
    ++recorded;
  }
  if (std::fclose(f) != 0) ok = fail("writing %s: %s", out.c_str(), std::strerror(errno));
  std::printf("can: %ld frames recorded from %s into %s\n", recorded, iface.c_str(), out.c_str());
  return ok;
}

bool mark(const std::string& iface, const std::string& kindName, long frame) {
  MarkerKind kind{};
  if (!markerKindByName(kindName, kind)) return fail("no marker kind '%s'", kindName.c_str());
  if (frame < 0 || frame > 0xFFFF) return fail("--frame %ld is not 0 .. 65535", frame);
  UniqueFd s = openRaw(iface);
  return s.valid() && sendMarker(s.get(), kind, static_cast<int>(frame));
}

bool await(const std::string& iface, const std::string& trigger, unsigned baseId, long count,
           long timeoutS) {
  UniqueFd s = openRaw(iface);
  if (!s.valid()) return false;
  if (!trigger.empty()) marker("TRIGGER-WAIT %s", trigger.c_str());
  GroupWatcher group(baseId);
  const std::int64_t deadline = monotonicNs() + timeoutS * 1'000'000'000;
  long seen = 0;
  while (seen < count) {
    const std::int64_t left = deadline - monotonicNs();
    can_frame frame{};
    const Received r =
        left > 0 ? receive(s.get(), left / 1'000'000 + 1, frame) : Received::kTimeout;
    if (r == Received::kError) return false;
    if (r == Received::kTimeout && monotonicNs() >= deadline)
      return fail("%ld of %ld groups from syclopd in %ld s", seen, count, timeoutS);
    if (r == Received::kFrame && group.closes(frame)) {
      ++seen;
      std::printf("can: group with reason %d\n", group.reason());
    }
  }
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::string command = argc > 1 ? argv[1] : "";
  syclop::board::Options opt(argc, argv, 2);
  std::string iface = opt.text("--iface", "vcan0");
  if (command == "selftest") {
    long frames = opt.number("--frames", 16);
    if (!opt.ok({"--iface", "--frames"})) return 2;
    return syclop::board::selftest(iface, frames) ? 0 : 1;
  }
  if (command == "record") {
    syclop::board::stopOnSignals();
    std::string out = opt.text("--out", "");
    long count = opt.number("--count", 0);
    long timeoutS = opt.number("--timeout-s", 30);
    if (!opt.ok({"--iface", "--out", "--count", "--timeout-s"})) return 2;
    if (out.empty()) return syclop::board::fail("record needs --out FILE"), 2;
    return syclop::board::record(iface, out, count, timeoutS) ? 0 : 1;
  }
  if (command == "mark") {
    std::string kind = opt.text("--kind", "");
    long frame = opt.number("--frame", 0);
    if (!opt.ok({"--iface", "--kind", "--frame"})) return 2;
    return syclop::board::mark(iface, kind, frame) ? 0 : 1;
  }
  if (command == "await") {
    std::string trigger = opt.text("--trigger", "");
    long count = opt.number("--count", 1);
    long base = opt.number("--base", 0x680);
    long timeoutS = opt.number("--timeout-s", 30);
    if (!opt.ok({"--iface", "--trigger", "--count", "--base", "--timeout-s"})) return 2;
    if (count < 1 || base < 0 || base > 0x7F9 || timeoutS <= 0)
      return syclop::board::fail("--count >= 1, --base 0 .. 0x7F9, --timeout-s > 0"), 2;
    return syclop::board::await(iface, trigger, unsigned(base), count, timeoutS) ? 0 : 1;
  }
  syclop::board::fail(
      "usage: can_probe selftest|record|mark|await [options] (see the header of can_probe.cpp)");
  return 2;
}
