// A USB Video Class camera served over USB/IP from userspace, for the emulated board's kernel to
// attach with Debian's `usbip attach` through vhci-hcd: uvcvideo, the USB core and vhci-hcd are
// the kernel's own; only the device is this program. It exists because neither virtual device
// controller of Debian's kernel carries a UVC gadget's stream (tests/emulated-board/README.md,
// "A USB camera for libcamera"): usbip-vudc fails every isochronous URB with -EXDEV and
// dummy_hcd cannot even bind usb_f_uvc's isochronous endpoint. This camera streams over a bulk
// endpoint instead, which UVC allows and uvcvideo supports.
//
// The device: one configuration, a video control interface (camera input terminal -> streaming
// output terminal, no controls) and a video streaming interface with one bulk IN endpoint and one
// format, uncompressed YUY2 of one frame size at one frame interval. The frames are grey PGM files
// turned into YUYV (Y = the grey level, U = V = 128). Streaming starts when the host commits the
// probe/commit negotiation and stops when it clears the endpoint's halt (what uvcvideo sends to
// a bulk camera at STREAMOFF); frames start one frame interval apart, each sent as payloads of
// the host's bulk transfer size with a 2-byte UVC payload header (FID toggled per frame, EOF on
// the last payload).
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

namespace syclop::board {
namespace {

// ---- frames -------------------------------------------------------------------------------

// Reads the next whitespace-separated header token of a PGM, skipping '#' comments.
bool pgmToken(std::istream& in, std::string& token) {
  token.clear();
  for (int c; (c = in.get()) != EOF;) {
    if (c == '#') {
      while ((c = in.get()) != EOF && c != '\n') {
      }
      continue;
    }
    if (std::isspace(c)) {
      if (!token.empty()) return true;
      continue;
    }
    token.push_back(char(c));
  }
  return !token.empty();
}

// A grey P5 PGM (maxval 255) of exactly width x height, as YUYV.
bool readPgmAsYuyv(const std::string& path, unsigned width, unsigned height,
                   std::vector<std::uint8_t>& yuyv) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open %s", path.c_str());
  std::string magic, w, h, maxval;
  if (!pgmToken(in, magic) || magic != "P5" || !pgmToken(in, w) || !pgmToken(in, h) ||
      !pgmToken(in, maxval) || maxval != "255")
    return fail("%s: not a binary 8-bit PGM (P5, maxval 255)", path.c_str());
  if (w != std::to_string(width) || h != std::to_string(height))
    return fail("%s is %sx%s, the camera %ux%u", path.c_str(), w.c_str(), h.c_str(), width, height);
  std::vector<std::uint8_t> grey(std::size_t(width) * height);
  in.read(reinterpret_cast<char*>(grey.data()), std::streamsize(grey.size()));
  if (in.gcount() != std::streamsize(grey.size()))
    return fail("%s: shorter than its %ux%u pixels", path.c_str(), width, height);
  yuyv.resize(grey.size() * 2);
  // YUYV 4:2:2 is Y0 U Y1 V per pixel pair; a grey camera has neutral chroma.
  for (std::size_t p = 0; p < grey.size(); ++p) {
    yuyv[2 * p] = grey[p];
    yuyv[2 * p + 1] = 128;
  }
  return true;
}

// ---- descriptors --------------------------------------------------------------------------

// Little-endian descriptor bytes (USB is little-endian; USB/IP headers are big-endian).
struct Bytes {
  std::vector<std::uint8_t> b;
  Bytes& u8(unsigned v) {
    b.push_back(std::uint8_t(v));
    return *this;
  }
  Bytes& u16(unsigned v) { return u8(v & 0xff).u8(v >> 8); }
  Bytes& u32(std::uint32_t v) { return u16(v & 0xffff).u16(v >> 16); }
  Bytes& raw(std::initializer_list<std::uint8_t> v) {
    b.insert(b.end(), v);
    return *this;
  }
  void put16(std::size_t at, unsigned v) {
    b[at] = std::uint8_t(v & 0xff);
    b[at + 1] = std::uint8_t(v >> 8);
  }
};

constexpr unsigned kVendor = 0x1d6b;   // Linux Foundation
constexpr unsigned kProduct = 0x0102;  // a test device id of theirs
constexpr unsigned kBulkMaxPacket = 512;
constexpr unsigned kStreamingEndpoint = 0x81;
constexpr unsigned kControlInterface = 0;
constexpr unsigned kStreamingInterface = 1;

struct Camera {
  unsigned width = 768;
  unsigned height = 576;
  std::uint32_t interval = 2'000'000;  // 100 ns units
  std::uint32_t frameBytes() const { return width * height * 2; }
};

std::vector<std::uint8_t> deviceDescriptor() {
  Bytes d;
  d.u8(18).u8(USB_DT_DEVICE).u16(0x0200);
  // Miscellaneous / common class / interface association: the two UVC interfaces are one function.
  d.u8(0xef).u8(0x02).u8(0x01).u8(64);
  d.u16(kVendor).u16(kProduct).u16(0x0100);
  d.u8(1).u8(2).u8(3).u8(1);  // manufacturer, product, serial strings; one configuration
  return d.b;
}

std::vector<std::uint8_t> configurationDescriptor(const Camera& cam) {
  Bytes d;
  d.u8(9).u8(USB_DT_CONFIG).u16(0).u8(2).u8(1).u8(0).u8(0x80).u8(250);
  // Interface association: interfaces 0 and 1 are one video function.
  d.u8(8).u8(USB_DT_INTERFACE_ASSOCIATION).u8(kControlInterface).u8(2);
  d.u8(USB_CLASS_VIDEO).u8(UVC_SC_VIDEO_INTERFACE_COLLECTION).u8(0).u8(2);
  // Video control interface, no endpoint (the status interrupt endpoint is optional).
  d.u8(9).u8(USB_DT_INTERFACE).u8(kControlInterface).u8(0).u8(0);
  d.u8(USB_CLASS_VIDEO).u8(UVC_SC_VIDEOCONTROL).u8(0).u8(2);
  const std::size_t vcHeader = d.b.size();
  d.u8(13).u8(USB_DT_CS_INTERFACE).u8(UVC_VC_HEADER).u16(0x0110).u16(0).u32(48'000'000);
  d.u8(1).u8(kStreamingInterface);
  // Input terminal 1, a camera without controls.
  d.u8(18).u8(USB_DT_CS_INTERFACE).u8(UVC_VC_INPUT_TERMINAL).u8(1).u16(UVC_ITT_CAMERA);
  d.u8(0).u8(0).u16(0).u16(0).u16(0).u8(3).u8(0).u8(0).u8(0);
  // Output terminal 2, the USB stream, fed by terminal 1.
  d.u8(9).u8(USB_DT_CS_INTERFACE).u8(UVC_VC_OUTPUT_TERMINAL).u8(2).u16(UVC_TT_STREAMING);
  d.u8(0).u8(1).u8(0);
  d.put16(vcHeader + 5, unsigned(d.b.size() - vcHeader));
  // Video streaming interface with its bulk endpoint.
  d.u8(9).u8(USB_DT_INTERFACE).u8(kStreamingInterface).u8(0).u8(1);
  d.u8(USB_CLASS_VIDEO).u8(UVC_SC_VIDEOSTREAMING).u8(0).u8(0);
  const std::size_t vsHeader = d.b.size();
  d.u8(14).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_INPUT_HEADER).u8(1).u16(0).u8(kStreamingEndpoint);
  d.u8(0).u8(2).u8(0).u8(0).u8(0).u8(1).u8(0);
  // Format 1: uncompressed YUY2, 16 bits per pixel, one frame descriptor.
  d.u8(27).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_FORMAT_UNCOMPRESSED).u8(1).u8(1);
  d.raw(
      {'Y', 'U', 'Y', '2', 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71});
  d.u8(16).u8(1).u8(0).u8(0).u8(0).u8(0);
  // Frame 1: the one size at the one interval.
  const std::uint32_t bitRate =
      std::uint32_t(std::uint64_t(cam.frameBytes()) * 8 * 10'000'000 / cam.interval);
  d.u8(30).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_FRAME_UNCOMPRESSED).u8(1).u8(0);
  d.u16(cam.width).u16(cam.height).u32(bitRate).u32(bitRate).u32(cam.frameBytes());
  d.u32(cam.interval).u8(1).u32(cam.interval);
  // Colour matching: BT.709 primaries and transfer, BT.601 matrix (the UVC defaults).
  d.u8(6).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_COLORFORMAT).u8(1).u8(1).u8(4);
  d.put16(vsHeader + 4, unsigned(d.b.size() - vsHeader));
  d.u8(7).u8(USB_DT_ENDPOINT).u8(kStreamingEndpoint).u8(USB_ENDPOINT_XFER_BULK);
  d.u16(kBulkMaxPacket).u8(0);
  d.put16(2, unsigned(d.b.size()));
  return d.b;
}

std::vector<std::uint8_t> stringDescriptor(unsigned index) {
  Bytes d;
  if (index == 0) {
    d.u8(4).u8(USB_DT_STRING).u16(0x0409);  // US English only
    return d.b;
  }
  static const char* const strings[] = {"SYCLOP", "SYCLOP emulated camera", "0001"};
  if (index > 3) return {};
  const std::string s = strings[index - 1];
  d.u8(unsigned(2 + 2 * s.size())).u8(USB_DT_STRING);
  for (char c : s) d.u16(std::uint8_t(c));  // UTF-16LE of ASCII
  return d.b;
}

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
  UsbipCamera(Camera cam, std::vector<std::vector<std::uint8_t>> frames, long hold,
              std::string busid)
      : cam_(cam), frames_(std::move(frames)), hold_(hold), busid_(std::move(busid)) {
    defaults(probe_);
    commit_ = probe_;
  }

  // Serves one attached connection until the host closes it (false on a protocol error).
  bool serve(int fd, std::int64_t deadline) {
    fd_ = fd;
    streaming_ = false;
    pending_.clear();
    for (;;) {
      const std::int64_t now = monotonicNs();
      if (deadline > 0 && now >= deadline) return true;
      if (streaming_ && !pending_.empty() && now >= nextFrameNs_ && !sendPayloads()) return false;
      // Wake for the next frame's start when transfers wait for it.
      std::int64_t wakeNs = deadline > 0 ? deadline : now + 1'000'000'000;
      if (streaming_ && !pending_.empty()) wakeNs = std::min(wakeNs, nextFrameNs_);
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

  long framesSent() const { return framesSent_; }

 private:
  void defaults(uvc_streaming_control& c) const {
    c = {};
    c.bmHint = 1;  // dwFrameInterval fixed
    c.bFormatIndex = 1;
    c.bFrameIndex = 1;
    c.dwFrameInterval = cam_.interval;
    c.dwMaxVideoFrameSize = cam_.frameBytes();
    // uvcvideo's bulk transfers are at most 32 packets; a payload of exactly one transfer lets
    // every transfer carry its own payload header.
    c.dwMaxPayloadTransferSize = 32 * kBulkMaxPacket;
    c.dwClockFrequency = 48'000'000;
    c.bmFramingInfo = 3;
    c.bPreferedVersion = 1;
    c.bMinVersion = 1;
    c.bMaxVersion = 1;
  }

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
  bool reply(std::uint32_t seqnum, const std::vector<std::uint8_t>& data, std::uint32_t asked) {
    return retSubmit(seqnum, 0, data.data(), std::min<std::size_t>(data.size(), asked));
  }
  bool stall(std::uint32_t seqnum) { return retSubmit(seqnum, -EPIPE, nullptr, 0); }

  bool command(const std::uint8_t* h) {
    const std::uint32_t cmd = be32(h), seqnum = be32(h + 4), dir = be32(h + 12);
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
      return control(seqnum, req, out);
    }
    if (ep == (kStreamingEndpoint & 0x0f) && dir == kDirIn) {
      if (pending_.empty() && firstTransfer_) {
        std::printf("usbip_camera: bulk transfers of %u bytes\n", length);
        firstTransfer_ = false;
      }
      pending_.push_back({seqnum, length});
      return true;
    }
    return stall(seqnum);
  }

  bool control(std::uint32_t seqnum, const usb_ctrlrequest& req,
               const std::vector<std::uint8_t>& data) {
    const unsigned type = req.bRequestType & USB_TYPE_MASK;
    const unsigned value = le16toh(req.wValue), index = le16toh(req.wIndex);
    const unsigned length = le16toh(req.wLength);
    if (type == USB_TYPE_STANDARD) {
      switch (req.bRequest) {
        case USB_REQ_GET_DESCRIPTOR:
          switch (value >> 8) {
            case USB_DT_DEVICE:
              return reply(seqnum, deviceDescriptor(), length);
            case USB_DT_CONFIG:
              return reply(seqnum, configurationDescriptor(cam_), length);
            case USB_DT_STRING: {
              const std::vector<std::uint8_t> s = stringDescriptor(value & 0xff);
              return s.empty() ? stall(seqnum) : reply(seqnum, s, length);
            }
            default:
              return stall(seqnum);  // no device qualifier, no BOS: a high-speed-only USB 2 device
          }
        case USB_REQ_GET_STATUS:
          return reply(seqnum, {0, 0}, length);
        case USB_REQ_GET_CONFIGURATION:
          return reply(seqnum, {1}, length);
        case USB_REQ_SET_CONFIGURATION:
        case USB_REQ_SET_INTERFACE:
          return retSubmit(seqnum, 0, nullptr, 0);
        case USB_REQ_CLEAR_FEATURE:
          // uvcvideo stops a bulk camera by clearing its streaming endpoint's halt.
          if ((req.bRequestType & USB_RECIP_MASK) == USB_RECIP_ENDPOINT &&
              index == kStreamingEndpoint && streaming_) {
            streaming_ = false;
            std::printf("usbip_camera: stream stopped after %ld frames\n", framesSent_);
          }
          return retSubmit(seqnum, 0, nullptr, 0);
        default:
          return stall(seqnum);
      }
    }
    const unsigned selector = value >> 8, interface = index & 0xff;
    if (type != USB_TYPE_CLASS || interface != kStreamingInterface ||
        (selector != UVC_VS_PROBE_CONTROL && selector != UVC_VS_COMMIT_CONTROL))
      return stall(seqnum);  // the control interface has no controls
    uvc_streaming_control& target = selector == UVC_VS_PROBE_CONTROL ? probe_ : commit_;
    const auto asBytes = [](const uvc_streaming_control& c) {
      const auto* p = reinterpret_cast<const std::uint8_t*>(&c);
      return std::vector<std::uint8_t>(p, p + sizeof c);
    };
    switch (req.bRequest) {
      case UVC_SET_CUR: {
        // One format, one frame size, one interval: whatever was asked, the answer is the stream
        // there is.
        uvc_streaming_control asked{};
        std::memcpy(&asked, data.data(), std::min(data.size(), sizeof asked));
        defaults(target);
        if (&target == &commit_) {
          std::printf("usbip_camera: commit: format %u frame %u interval %u\n", asked.bFormatIndex,
                      asked.bFrameIndex, asked.dwFrameInterval);
          startStream();
        }
        return retSubmit(seqnum, 0, nullptr, data.size());
      }
      case UVC_GET_CUR:
        return reply(seqnum, asBytes(target), length);
      case UVC_GET_MIN:
      case UVC_GET_MAX:
      case UVC_GET_DEF: {
        uvc_streaming_control d;
        defaults(d);
        return reply(seqnum, asBytes(d), length);
      }
      case UVC_GET_RES:
        return reply(seqnum, asBytes(uvc_streaming_control{}), length);
      case UVC_GET_LEN:
        return reply(seqnum, {sizeof(uvc_streaming_control), 0}, length);
      case UVC_GET_INFO:
        return reply(seqnum, {3}, length);  // GET and SET supported
      default:
        return stall(seqnum);
    }
  }

  void startStream() {
    streaming_ = true;
    offset_ = 0;
    nextFrameNs_ = monotonicNs();
    std::printf("usbip_camera: streaming\n");
  }

  // Answers pending bulk transfers with the current frame's payloads; after its last payload the
  // rest wait for the next frame's start.
  bool sendPayloads() {
    const std::size_t index = hold_ > 0 ? std::size_t(framesSent_ / hold_) % frames_.size() : 0;
    const std::vector<std::uint8_t>& frame = frames_[index];
    while (!pending_.empty()) {
      const Urb urb = pending_.front();
      pending_.pop_front();
      if (urb.length <= 2)
        return fail("a bulk transfer of %u bytes cannot hold a payload", urb.length);
      const std::size_t n = std::min<std::size_t>(urb.length - 2, frame.size() - offset_);
      const bool last = offset_ + n == frame.size();
      payload_.resize(2 + n);
      payload_[0] = 2;  // header length
      payload_[1] = std::uint8_t(UVC_STREAM_EOH | fid_ | (last ? UVC_STREAM_EOF : 0));
      std::memcpy(payload_.data() + 2, frame.data() + offset_, n);
      if (!retSubmit(urb.seqnum, 0, payload_.data(), payload_.size())) return false;
      offset_ += n;
      if (last) {
        offset_ = 0;
        fid_ ^= UVC_STREAM_FID;
        ++framesSent_;
        if (framesSent_ % 10 == 0) std::printf("usbip_camera: %ld frames sent\n", framesSent_);
        nextFrameNs_ += std::int64_t(cam_.interval) * 100;
        // A host that fell behind gets the next frame at once rather than a burst.
        nextFrameNs_ = std::max(nextFrameNs_, monotonicNs());
        return true;
      }
    }
    return true;
  }

  Camera cam_;
  std::vector<std::vector<std::uint8_t>> frames_;
  long hold_;
  std::string busid_;
  int fd_ = -1;
  uvc_streaming_control probe_{};
  uvc_streaming_control commit_{};
  std::deque<Urb> pending_;
  std::vector<std::uint8_t> payload_;
  bool streaming_ = false;
  bool firstTransfer_ = true;
  std::size_t offset_ = 0;
  std::uint8_t fid_ = 0;
  std::int64_t nextFrameNs_ = 0;
  long framesSent_ = 0;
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

bool run(UsbipCamera& camera, unsigned port, const std::string& busid, std::int64_t deadline) {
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
  std::printf("usbip_camera: done: %ld frames sent\n", camera.framesSent());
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
    std::vector<std::uint8_t> yuyv;
    if (!readPgmAsYuyv(argv[i], cam.width, cam.height, yuyv)) return 1;
    frames.push_back(std::move(yuyv));
  }
  UsbipCamera camera(cam, std::move(frames), hold, busid);
  const std::int64_t deadline = seconds > 0 ? monotonicNs() + seconds * 1'000'000'000LL : 0;
  return run(camera, unsigned(port), busid, deadline) ? 0 : 1;
}
