// A USB Video Class camera served over USB/IP from userspace, for the emulated board's kernel to
// attach with Debian's `usbip attach` through vhci-hcd: uvcvideo, the USB core and vhci-hcd are
// the kernel's own; only the device is this program. It exists because neither virtual device
// controller of Debian's kernel carries a UVC gadget's stream (tests/emulated-board/README.md,
// "A USB camera for libcamera"): usbip-vudc fails every isochronous URB with -EXDEV and
// dummy_hcd cannot even bind usb_f_uvc's isochronous endpoint. This camera streams over a bulk
// endpoint instead, which UVC allows and uvcvideo supports.
//
// The camera itself (descriptors, probe/commit, payloads) is uvc_device.hpp's UvcDevice.
//
// The USB/IP side (Documentation/usb/usbip_protocol.rst): the program listens on TCP, answers
// OP_REQ_DEVLIST and OP_REQ_IMPORT for its one device (bus id `--busid`), and then serves
// USBIP_CMD_SUBMIT / USBIP_CMD_UNLINK on the same connection, which `usbip attach` has handed to
// vhci-hcd. When vhci-hcd closes the connection (usbip detach: the camera unplugged) the program
// waits for the next import.
//
// Usage: usbip_camera [--port 3240] [--busid 1-1] [--width 768] [--height 576]
//                     [--interval 2000000] [--hold 0] [--seconds 0] FRAME.pgm...
//   --interval  the frame interval in 100 ns units (2000000: 5 frames/s)
//   --hold      frames sent before moving to the next PGM (0: the first PGM only)
//   --seconds   stop after S seconds (0: run until killed)
#include <arpa/inet.h>
#include <endian.h>
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/video.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <deque>
#include <fstream>
#include <string>
#include <vector>

#include "probe_util.hpp"
#include "uvc_device.hpp"

namespace syclop::board {
namespace {

// ---- USB/IP -------------------------------------------------------------------------------

constexpr std::uint16_t kUsbipVersion = 0x0111;
constexpr std::uint16_t kOpReqDevlist = 0x8005;
constexpr std::uint16_t kOpRepDevlist = 0x0005;
constexpr std::uint16_t kOpReqImport = 0x8003;
constexpr std::uint16_t kOpRepImport = 0x0003;
constexpr std::uint32_t kCmdSubmit = 1;
constexpr std::uint32_t kCmdUnlink = 2;
constexpr std::uint32_t kRetSubmit = 3;
constexpr std::uint32_t kRetUnlink = 4;
constexpr std::uint32_t kDirIn = 1;
constexpr std::uint32_t kSpeedHigh = 3;  // enum usb_device_speed USB_SPEED_HIGH

// Big-endian fields of the USB/IP headers.
std::uint32_t be32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}
void putBe32(std::uint8_t* p, std::uint32_t v) {
  p[0] = std::uint8_t(v >> 24);
  p[1] = std::uint8_t(v >> 16);
  p[2] = std::uint8_t(v >> 8);
  p[3] = std::uint8_t(v);
}
void putBe16(std::uint8_t* p, unsigned v) {
  p[0] = std::uint8_t(v >> 8);
  p[1] = std::uint8_t(v);
}

bool readAll(int fd, void* data, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= std::size_t(r);
  }
  return true;
}

bool writeAll(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = ::write(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return fail("write to the USB/IP connection: %s", std::strerror(errno));
    p += r;
    n -= std::size_t(r);
  }
  return true;
}

// struct usbip_usb_device of the protocol: 312 bytes.
std::vector<std::uint8_t> usbipDevice(const std::string& busid) {
  std::vector<std::uint8_t> d(312, 0);
  const std::string path = "/sys/devices/syclop/usbip_camera/" + busid;
  std::memcpy(d.data(), path.data(), std::min<std::size_t>(path.size(), 255));
  std::memcpy(d.data() + 256, busid.data(), std::min<std::size_t>(busid.size(), 31));
  putBe32(d.data() + 288, 1);  // busnum
  putBe32(d.data() + 292, 1);  // devnum
  putBe32(d.data() + 296, kSpeedHigh);
  putBe16(d.data() + 300, kVendor);
  putBe16(d.data() + 302, kProduct);
  putBe16(d.data() + 304, 0x0100);
  d[306] = 0xef;  // class, subclass, protocol as in the device descriptor
  d[307] = 0x02;
  d[308] = 0x01;
  d[309] = 1;  // bConfigurationValue
  d[310] = 1;  // bNumConfigurations
  d[311] = 2;  // bNumInterfaces
  return d;
}

// One URB the host submitted: its USB/IP sequence number and what it asks for.
struct Urb {
  std::uint32_t seqnum = 0;
  std::uint32_t length = 0;
};

class UsbipCamera {
 public:
  explicit UsbipCamera(UvcDevice& device) : device_(device) {}

  // Serves one attached connection until the host closes it (false on a protocol error).
  bool serve(int fd, std::int64_t deadline) {
    fd_ = fd;
    device_.reset();
    pending_.clear();
    for (;;) {
      const std::int64_t now = monotonicNs();
      if (deadline > 0 && now >= deadline) return true;
      if (device_.streaming() && !pending_.empty() && now >= device_.nextFrameNs() &&
          !sendPayloads())
        return false;
      // Wake for the next frame's start when transfers wait for it.
      std::int64_t wakeNs = deadline > 0 ? deadline : now + 1'000'000'000;
      if (device_.streaming() && !pending_.empty())
        wakeNs = std::min(wakeNs, device_.nextFrameNs());
      pollfd p{fd_, POLLIN, 0};
      const int timeoutMs = int(std::max<std::int64_t>(0, wakeNs - now) / 1'000'000) + 1;
      if (::poll(&p, 1, timeoutMs) < 0 && errno != EINTR)
        return fail("poll: %s", std::strerror(errno));
      if (p.revents & (POLLIN | POLLHUP | POLLERR)) {
        std::uint8_t header[48];
        if (!readAll(fd_, header, sizeof header)) {
          std::printf("usbip_camera: the host closed the connection (detached)\n");
          return true;
        }
        if (!command(header)) return false;
      }
    }
  }

 private:
  // Completes URB `seqnum`: `n` bytes of `data` for an IN transfer; for an OUT transfer `data` is
  // null and `n` the bytes taken from the host.
  bool retSubmit(std::uint32_t seqnum, int status, const std::uint8_t* data, std::size_t n) {
    std::uint8_t h[48] = {};
    putBe32(h, kRetSubmit);
    putBe32(h + 4, seqnum);
    putBe32(h + 20, std::uint32_t(status));
    putBe32(h + 24, std::uint32_t(n));
    if (!writeAll(fd_, h, sizeof h)) return false;
    return !data || n == 0 || writeAll(fd_, data, n);
  }

  bool command(const std::uint8_t* h) {
    const std::uint32_t cmd = be32(h);
    const std::uint32_t seqnum = be32(h + 4);
    const std::uint32_t dir = be32(h + 12);
    const std::uint32_t ep = be32(h + 16);
    if (cmd == kCmdUnlink) {
      const std::uint32_t victim = be32(h + 20);
      const auto it = std::find_if(pending_.begin(), pending_.end(),
                                   [&](const Urb& u) { return u.seqnum == victim; });
      const bool found = it != pending_.end();
      if (found) pending_.erase(it);
      std::uint8_t r[48] = {};
      putBe32(r, kRetUnlink);
      putBe32(r + 4, seqnum);
      // -ECONNRESET: the URB was pending and is given back unlinked; 0: it had completed.
      putBe32(r + 20, found ? std::uint32_t(-ECONNRESET) : 0);
      return writeAll(fd_, r, sizeof r);
    }
    if (cmd != kCmdSubmit) return fail("unknown USB/IP command %u", cmd);
    const std::uint32_t length = be32(h + 24);
    if (be32(h + 32) != 0 && be32(h + 32) != 0xffffffff)
      return fail("an isochronous URB on endpoint %u: this camera has none", ep);
    std::vector<std::uint8_t> out;
    if (dir != kDirIn && length > 0) {
      out.resize(length);
      if (!readAll(fd_, out.data(), length)) return fail("the URB's data was cut");
    }
    if (ep == 0) {
      usb_ctrlrequest req;
      std::memcpy(&req, h + 40, sizeof req);
      const ControlReply r = device_.control(req, out);
      if (r.stall) return retSubmit(seqnum, -EPIPE, nullptr, 0);
      if (dir != kDirIn) return retSubmit(seqnum, 0, nullptr, r.taken);
      return retSubmit(seqnum, 0, r.data.data(), std::min<std::size_t>(r.data.size(), length));
    }
    if (ep == (kStreamingEndpoint & 0x0f) && dir == kDirIn) {
      if (length <= 2) return fail("a bulk transfer of %u bytes cannot hold a payload", length);
      if (firstTransfer_) {
        std::printf("usbip_camera: bulk transfers of %u bytes\n", length);
        firstTransfer_ = false;
      }
      pending_.push_back({seqnum, length});
      return true;
    }
    return retSubmit(seqnum, -EPIPE, nullptr, 0);
  }

  // Answers pending bulk transfers with the frame's payloads up to its last one.
  bool sendPayloads() {
    while (!pending_.empty()) {
      const Urb urb = pending_.front();
      pending_.pop_front();
      const bool last = device_.payload(urb.length, payload_);
      if (!retSubmit(urb.seqnum, 0, payload_.data(), payload_.size())) return false;
      if (last) return true;
    }
    return true;
  }

  UvcDevice& device_;
  int fd_ = -1;
  std::deque<Urb> pending_;
  std::vector<std::uint8_t> payload_;
  bool firstTransfer_ = true;
};

// The USB/IP operations before the attach: a device list (usbip list -r) or an import (usbip
// attach), after which the connection carries URBs. True with `imported` set when it did.
bool handshake(int fd, const std::string& busid, bool& imported) {
  imported = false;
  std::uint8_t op[8];
  if (!readAll(fd, op, sizeof op)) return fail("the USB/IP client closed before its request");
  const unsigned code = unsigned(op[2]) << 8 | op[3];
  std::vector<std::uint8_t> device = usbipDevice(busid);
  if (code == kOpReqDevlist) {
    std::vector<std::uint8_t> r(12, 0);
    putBe16(r.data(), kUsbipVersion);
    putBe16(r.data() + 2, kOpRepDevlist);
    putBe32(r.data() + 8, 1);
    r.insert(r.end(), device.begin(), device.end());
    // Each interface: class, subclass, protocol, padding.
    r.insert(r.end(), {USB_CLASS_VIDEO, UVC_SC_VIDEOCONTROL, 0, 0, USB_CLASS_VIDEO,
                       UVC_SC_VIDEOSTREAMING, 0, 0});
    return writeAll(fd, r.data(), r.size());
  }
  if (code != kOpReqImport) return fail("unknown USB/IP operation 0x%04x", code);
  char asked[32];
  if (!readAll(fd, asked, sizeof asked)) return fail("the import request was cut");
  asked[31] = '\0';
  std::vector<std::uint8_t> r(8, 0);
  putBe16(r.data(), kUsbipVersion);
  putBe16(r.data() + 2, kOpRepImport);
  if (busid != asked) {
    std::printf("usbip_camera: import of unknown bus id '%s' refused\n", asked);
    putBe32(r.data() + 4, 1);
    return writeAll(fd, r.data(), r.size());
  }
  r.insert(r.end(), device.begin(), device.end());
  if (!writeAll(fd, r.data(), r.size())) return false;
  imported = true;
  return true;
}

bool run(UvcDevice& device, UsbipCamera& camera, unsigned port, const std::string& busid,
         std::int64_t deadline) {
  UniqueFd listener(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!listener.valid()) return fail("socket: %s", std::strerror(errno));
  const int on = 1;
  ::setsockopt(listener.get(), SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(std::uint16_t(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(listener.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(listener.get(), 4) != 0)
    return fail("cannot listen on 127.0.0.1:%u: %s", port, std::strerror(errno));
  std::printf("usbip_camera: listening on 127.0.0.1:%u, bus id %s\n", port, busid.c_str());
  for (;;) {
    const std::int64_t now = monotonicNs();
    if (deadline > 0 && now >= deadline) break;
    pollfd p{listener.get(), POLLIN, 0};
    const int timeoutMs = deadline > 0 ? int((deadline - now) / 1'000'000) + 1 : -1;
    if (::poll(&p, 1, timeoutMs) <= 0) continue;
    UniqueFd conn(::accept4(listener.get(), nullptr, nullptr, SOCK_CLOEXEC));
    if (!conn.valid()) return fail("accept: %s", std::strerror(errno));
    // Small URB replies must not wait for Nagle's algorithm.
    ::setsockopt(conn.get(), IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    bool imported = false;
    if (!handshake(conn.get(), busid, imported)) continue;
    if (!imported) continue;
    std::printf("usbip_camera: attached\n");
    if (!camera.serve(conn.get(), deadline)) return false;
  }
  std::printf("usbip_camera: done: %ld frames sent\n", device.framesSent());
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  using namespace syclop::board;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  // The options come first, the frames after them.
  int first = 1;
  while (first + 1 < argc && argv[first][0] == '-') first += 2;
  Options opt(first, argv, 1);
  Camera cam;
  const long port = opt.number("--port", 3240);
  const std::string busid = opt.text("--busid", "1-1");
  cam.width = unsigned(opt.number("--width", 768));
  cam.height = unsigned(opt.number("--height", 576));
  cam.interval = std::uint32_t(opt.number("--interval", 2'000'000));
  const long hold = opt.number("--hold", 0);
  const long seconds = opt.number("--seconds", 0);
  if (!opt.ok({"--port", "--busid", "--width", "--height", "--interval", "--hold", "--seconds"}))
    return 2;
  if (first >= argc) return fail("usage: usbip_camera [options] FRAME.pgm..."), 2;
  if (port <= 0 || port > 65535 || busid.size() > 31 || cam.interval == 0)
    return fail("--port must be 1 .. 65535, --busid at most 31 characters, --interval > 0"), 2;
  std::vector<std::vector<std::uint8_t>> frames;
  for (int i = first; i < argc; ++i) {
    std::vector<std::uint8_t> grey;
    if (!readPgm(argv[i], cam.width, cam.height, grey)) return 1;
    frames.push_back(std::move(grey));
  }
  UvcDevice device(cam, frames, hold, "usbip_camera");
  UsbipCamera camera(device);
  const std::int64_t deadline = seconds > 0 ? monotonicNs() + seconds * 1'000'000'000LL : 0;
  return run(device, camera, unsigned(port), busid, deadline) ? 0 : 1;
}
