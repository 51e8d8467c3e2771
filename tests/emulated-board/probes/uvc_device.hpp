// The USB Video Class camera the emulated board's USB transports serve (usbip_camera over
// USB/IP, usbredir_camera to QEMU's usb-redir): its descriptors, its probe/commit negotiation and
// the payloads of its bulk stream. Transport-free: each program maps its own requests onto
// UvcDevice::control() and UvcDevice::payload().
//
// The device: one configuration, a video control interface (camera input terminal -> streaming
// output terminal, no controls) and a video streaming interface with one bulk IN endpoint and one
// two formats, uncompressed YUY2 and NV12, each of one frame size at one frame interval. The frames
// are grey PGM files (Y = the grey level, U = V = 128). Streaming starts when the host commits the
// probe/commit negotiation and stops when it clears the endpoint's halt (what uvcvideo sends to
// a bulk camera at STREAMOFF); frames start one frame interval apart, each sent as payloads of
// the host's bulk transfer size with a 2-byte UVC payload header (FID toggled per frame, EOF on
// the last payload).
#pragma once

#include <endian.h>
#include <linux/usb/ch9.h>
#include <linux/usb/video.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "probe_util.hpp"

namespace syclop::board {

// ---- frames -------------------------------------------------------------------------------

// Reads the next whitespace-separated header token of a PGM, skipping '#' comments.
inline bool pgmToken(std::istream& in, std::string& token) {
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

// A grey P5 PGM (maxval 255) of exactly width x height.
inline bool readPgm(const std::string& path, unsigned width, unsigned height,
                    std::vector<std::uint8_t>& grey) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open %s", path.c_str());
  std::string magic, w, h, maxval;
  if (!pgmToken(in, magic) || magic != "P5" || !pgmToken(in, w) || !pgmToken(in, h) ||
      !pgmToken(in, maxval) || maxval != "255")
    return fail("%s: not a binary 8-bit PGM (P5, maxval 255)", path.c_str());
  if (w != std::to_string(width) || h != std::to_string(height))
    return fail("%s is %sx%s, the camera %ux%u", path.c_str(), w.c_str(), h.c_str(), width, height);
  grey.resize(std::size_t(width) * height);
  in.read(reinterpret_cast<char*>(grey.data()), std::streamsize(grey.size()));
  if (in.gcount() != std::streamsize(grey.size()))
    return fail("%s: shorter than its %ux%u pixels", path.c_str(), width, height);
  return true;
}

// The camera's formats, by their UVC format index. A grey camera has neutral chroma (128).
enum class Format { kYuyv = 1, kNv12 = 2 };

// YUYV 4:2:2: Y0 U Y1 V per pixel pair.
inline std::vector<std::uint8_t> greyToYuyv(const std::vector<std::uint8_t>& grey) {
  std::vector<std::uint8_t> out(grey.size() * 2);
  for (std::size_t p = 0; p < grey.size(); ++p) {
    out[2 * p] = grey[p];
    out[2 * p + 1] = 128;
  }
  return out;
}

// NV12 4:2:0: the Y plane, then one interleaved U V pair per 2 x 2 pixels.
inline std::vector<std::uint8_t> greyToNv12(const std::vector<std::uint8_t>& grey) {
  std::vector<std::uint8_t> out(grey);
  out.resize(grey.size() + grey.size() / 2, 128);
  return out;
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
  std::uint32_t frameBytes(Format f) const {
    return f == Format::kYuyv ? width * height * 2 : width * height * 3 / 2;
  }
};

inline std::vector<std::uint8_t> deviceDescriptor() {
  Bytes d;
  d.u8(18).u8(USB_DT_DEVICE).u16(0x0200);
  // Miscellaneous / common class / interface association: the two UVC interfaces are one function.
  d.u8(0xef).u8(0x02).u8(0x01).u8(64);
  d.u16(kVendor).u16(kProduct).u16(0x0100);
  d.u8(1).u8(2).u8(3).u8(1);  // manufacturer, product, serial strings; one configuration
  return d.b;
}

inline std::vector<std::uint8_t> configurationDescriptor(const Camera& cam) {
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
  // Two formats, no per-format controls.
  d.u8(15).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_INPUT_HEADER).u8(2).u16(0).u8(kStreamingEndpoint);
  d.u8(0).u8(2).u8(0).u8(0).u8(0).u8(1).u8(0).u8(0);
  // Format 1: YUY2, 16 bits per pixel; format 2: NV12, 12 bits per pixel (what a Raspberry Pi
  // camera gives through libcamera). One frame descriptor each.
  for (const Format f : {Format::kYuyv, Format::kNv12}) {
    const bool yuyv = f == Format::kYuyv;
    d.u8(27).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_FORMAT_UNCOMPRESSED).u8(unsigned(f)).u8(1);
    d.raw({std::uint8_t(yuyv ? 'Y' : 'N'), std::uint8_t(yuyv ? 'U' : 'V'),
           std::uint8_t(yuyv ? 'Y' : '1'), std::uint8_t(yuyv ? '2' : '2'), 0x00, 0x00, 0x10, 0x00,
           0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71});
    d.u8(yuyv ? 16 : 12).u8(1).u8(0).u8(0).u8(0).u8(0);
    // Frame 1: the one size at the one interval.
    const std::uint32_t bitRate =
        std::uint32_t(std::uint64_t(cam.frameBytes(f)) * 8 * 10'000'000 / cam.interval);
    d.u8(30).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_FRAME_UNCOMPRESSED).u8(1).u8(0);
    d.u16(cam.width).u16(cam.height).u32(bitRate).u32(bitRate).u32(cam.frameBytes(f));
    d.u32(cam.interval).u8(1).u32(cam.interval);
    // Colour matching: BT.709 primaries and transfer, BT.601 matrix (the UVC defaults).
    d.u8(6).u8(USB_DT_CS_INTERFACE).u8(UVC_VS_COLORFORMAT).u8(1).u8(1).u8(4);
  }
  d.put16(vsHeader + 4, unsigned(d.b.size() - vsHeader));
  d.u8(7).u8(USB_DT_ENDPOINT).u8(kStreamingEndpoint).u8(USB_ENDPOINT_XFER_BULK);
  d.u16(kBulkMaxPacket).u8(0);
  d.put16(2, unsigned(d.b.size()));
  return d.b;
}

inline std::vector<std::uint8_t> stringDescriptor(unsigned index) {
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

// ---- the function -------------------------------------------------------------------------

// The answer to one control request: a stall, or the data of an IN stage (trimmed to wLength by
// the caller), or the bytes of an OUT stage taken.
struct ControlReply {
  bool stall = false;
  std::vector<std::uint8_t> data;
  std::size_t taken = 0;
};

class UvcDevice {
 public:
  // `grey`: the frames, width x height grey levels each.
  UvcDevice(Camera cam, const std::vector<std::vector<std::uint8_t>>& grey, long hold,
            const char* name)
      : cam_(cam), hold_(hold), name_(name) {
    for (const std::vector<std::uint8_t>& g : grey) {
      yuyv_.push_back(greyToYuyv(g));
      nv12_.push_back(greyToNv12(g));
    }
    defaults(probe_, Format::kYuyv);
    commit_ = probe_;
  }

  bool streaming() const { return streaming_; }
  // When the next frame may start (monotonic ns); payloads wait for it after a frame's last one.
  std::int64_t nextFrameNs() const { return nextFrameNs_; }
  long framesSent() const { return framesSent_; }
  // The device was reset or unplugged: no stream until the next commit.
  void reset() {
    streaming_ = false;
    offset_ = 0;
  }
  // Shows frame `index` (of the constructor's) from the next frame on, in place of the `hold`
  // rotation; a frame already begun is finished as it was.
  void show(std::size_t index) { shown_ = long(index % yuyv_.size()); }
  // The frame being sent (or last sent), and how many frames of it were sent whole.
  std::size_t current() const { return current_; }
  long currentSentWhole() const { return currentSentWhole_; }

  // A control request on endpoint 0 (SET_ADDRESS excepted: the host controller answers it);
  // `out` holds the OUT stage's bytes.
  ControlReply control(const usb_ctrlrequest& req, const std::vector<std::uint8_t>& out) {
    const unsigned type = req.bRequestType & USB_TYPE_MASK;
    const unsigned value = le16toh(req.wValue);
    const unsigned index = le16toh(req.wIndex);
    ControlReply r;
    if (type == USB_TYPE_STANDARD) {
      switch (req.bRequest) {
        case USB_REQ_GET_DESCRIPTOR:
          switch (value >> 8) {
            case USB_DT_DEVICE:
              r.data = deviceDescriptor();
              return r;
            case USB_DT_CONFIG:
              r.data = configurationDescriptor(cam_);
              return r;
            case USB_DT_STRING:
              r.data = stringDescriptor(value & 0xff);
              r.stall = r.data.empty();
              return r;
            default:
              r.stall = true;  // no device qualifier, no BOS: a high-speed-only USB 2 device
              return r;
          }
        case USB_REQ_GET_STATUS:
          r.data = {0, 0};
          return r;
        case USB_REQ_GET_CONFIGURATION:
          r.data = {1};
          return r;
        case USB_REQ_SET_CONFIGURATION:
        case USB_REQ_SET_INTERFACE:
          return r;
        case USB_REQ_CLEAR_FEATURE:
          // uvcvideo stops a bulk camera by clearing its streaming endpoint's halt.
          if ((req.bRequestType & USB_RECIP_MASK) == USB_RECIP_ENDPOINT &&
              index == kStreamingEndpoint && streaming_) {
            streaming_ = false;
            std::printf("%s: stream stopped after %ld frames\n", name_, framesSent_);
          }
          return r;
        default:
          r.stall = true;
          return r;
      }
    }
    const unsigned selector = value >> 8, interface = index & 0xff;
    if (type != USB_TYPE_CLASS || interface != kStreamingInterface ||
        (selector != UVC_VS_PROBE_CONTROL && selector != UVC_VS_COMMIT_CONTROL)) {
      r.stall = true;  // the control interface has no controls
      return r;
    }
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
        std::memcpy(&asked, out.data(), std::min(out.size(), sizeof asked));
        defaults(target,
                 asked.bFormatIndex == unsigned(Format::kNv12) ? Format::kNv12 : Format::kYuyv);
        if (&target == &commit_) {
          std::printf("%s: commit: format %u frame %u interval %u\n", name_, asked.bFormatIndex,
                      asked.bFrameIndex, asked.dwFrameInterval);
          streaming_ = true;
          offset_ = 0;
          nextFrameNs_ = monotonicNs();
        }
        r.taken = out.size();
        return r;
      }
      case UVC_GET_CUR:
        r.data = asBytes(target);
        return r;
      case UVC_GET_MIN:
      case UVC_GET_MAX:
      case UVC_GET_DEF: {
        // The limits of the format being negotiated; the default is the first format.
        uvc_streaming_control d;
        defaults(d, req.bRequest == UVC_GET_DEF ? Format::kYuyv : Format(target.bFormatIndex));
        r.data = asBytes(d);
        return r;
      }
      case UVC_GET_RES:
        r.data = asBytes(uvc_streaming_control{});
        return r;
      case UVC_GET_LEN:
        r.data = {sizeof(uvc_streaming_control), 0};
        return r;
      case UVC_GET_INFO:
        r.data = {3};  // GET and SET supported
        return r;
      default:
        r.stall = true;
        return r;
    }
  }

  // The next payload of the stream for a bulk IN transfer of `length` (> 2) bytes, in `out`;
  // true when it was the frame's last (the next waits for nextFrameNs()).
  bool payload(std::size_t length, std::vector<std::uint8_t>& out) {
    if (offset_ == 0) {  // a frame begins: which one
      const std::size_t index = shown_ >= 0 ? std::size_t(shown_)
                                : hold_ > 0 ? std::size_t(framesSent_ / hold_) % yuyv_.size()
                                            : 0;
      if (index != current_) currentSentWhole_ = 0;
      current_ = index;
    }
    const std::vector<std::uint8_t>& frame =
        commit_.bFormatIndex == unsigned(Format::kNv12) ? nv12_[current_] : yuyv_[current_];
    const std::size_t n = std::min(length - 2, frame.size() - offset_);
    const bool last = offset_ + n == frame.size();
    out.resize(2 + n);
    out[0] = 2;  // header length
    out[1] = std::uint8_t(UVC_STREAM_EOH | fid_ | (last ? UVC_STREAM_EOF : 0));
    std::memcpy(out.data() + 2, frame.data() + offset_, n);
    offset_ += n;
    if (!last) return false;
    offset_ = 0;
    fid_ ^= UVC_STREAM_FID;
    ++framesSent_;
    ++currentSentWhole_;
    if (framesSent_ % 10 == 0) std::printf("%s: %ld frames sent\n", name_, framesSent_);
    nextFrameNs_ += std::int64_t(cam_.interval) * 100;
    // A host that fell behind gets the next frame at once rather than a burst.
    nextFrameNs_ = std::max(nextFrameNs_, monotonicNs());
    return true;
  }

 private:
  void defaults(uvc_streaming_control& c, Format f) const {
    c = {};
    c.bmHint = 1;  // dwFrameInterval fixed
    c.bFormatIndex = std::uint8_t(f);
    c.bFrameIndex = 1;
    c.dwFrameInterval = cam_.interval;
    c.dwMaxVideoFrameSize = cam_.frameBytes(f);
    // uvcvideo's bulk transfers are at most 32 packets; a payload of exactly one transfer lets
    // every transfer carry its own payload header.
    c.dwMaxPayloadTransferSize = 32 * kBulkMaxPacket;
    c.dwClockFrequency = 48'000'000;
    c.bmFramingInfo = 3;
    c.bPreferedVersion = 1;
    c.bMinVersion = 1;
    c.bMaxVersion = 1;
  }

  Camera cam_;
  std::vector<std::vector<std::uint8_t>> yuyv_;
  std::vector<std::vector<std::uint8_t>> nv12_;
  long hold_;
  const char* name_;
  uvc_streaming_control probe_{};
  uvc_streaming_control commit_{};
  bool streaming_ = false;
  std::size_t offset_ = 0;
  std::uint8_t fid_ = 0;
  std::int64_t nextFrameNs_ = 0;
  long framesSent_ = 0;
  long shown_ = -1;  // show()'s frame; -1: the hold rotation
  std::size_t current_ = 0;
  long currentSentWhole_ = 0;
};

}  // namespace syclop::board
