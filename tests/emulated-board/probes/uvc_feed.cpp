// The camera side of a USB Video Class gadget (configfs function uvc, kernel module usb_f_uvc):
// the gadget's V4L2 *output* node only becomes a camera on the bus when a program answers it.
// The kernel forwards every class request of the two UVC interfaces to userspace as
// UVC_EVENT_SETUP (then UVC_EVENT_DATA for the data stage of a SET_CUR), and turns the host's
// SET_INTERFACE on the streaming interface into UVC_EVENT_STREAMON / UVC_EVENT_STREAMOFF. This
// program
//   - negotiates probe/commit for the one format the gadget describes (uncompressed YUYV, one
//     frame size, one interval), stalls the video control interface's requests (the gadget
//     declares no control worth emulating, and a stall is what a camera without it answers);
//   - on STREAMON allocates the output buffers and keeps them filled with YUYV frames built from
//     grey PGM frames (Y = the grey level, U = V = 128: a grey camera), cycling through them every
//     `--hold` buffers (0: the first frame only);
//   - prints a line per event and a summary of the buffers it delivered.
// It subscribes to the events before anything else: usb_f_uvc keeps the gadget disconnected
// (usb_function_deactivate) until a program subscribes to UVC_EVENT_SETUP.
//
// Usage: uvc_feed --device /dev/videoN --width W --height H --interval 100NS --max-payload BYTES
//                 [--streaming-interface N] [--hold BUFFERS] [--seconds S] FRAME.pgm...
//   --max-payload is dwMaxPayloadTransferSize: the streaming endpoint's bytes per (micro)frame,
//                 which uvcvideo uses to pick the alternate setting.
//   --seconds     stop after S seconds (0: run until killed).
// Exit 0 at the end of --seconds; 1 with the reason on stderr on an error.
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/g_uvc.h>
#include <linux/usb/video.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <cstdint>
#include <string>
#include <vector>

#include "probe_util.hpp"
#include "uvc_device.hpp"  // the frames: readPgm, greyToYuyv

namespace syclop::board {
namespace {

// The stream the gadget describes, as negotiated with the host.
struct StreamSettings {
  unsigned width = 0;
  unsigned height = 0;
  std::uint32_t interval = 0;    // 100 ns units
  std::uint32_t maxPayload = 0;  // bytes per (micro)frame on the streaming endpoint
  unsigned streamingInterface = 1;
};

struct Mapped {
  void* data = MAP_FAILED;
  std::size_t length = 0;
};

class Feeder {
 public:
  Feeder(std::string path, StreamSettings settings, std::vector<std::vector<std::uint8_t>> yuyv,
         long hold)
      : path_(std::move(path)), settings_(settings), frames_(std::move(yuyv)), hold_(hold) {}

  bool open() {
    fd_ = UniqueFd(::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
    if (!fd_.valid()) return fail("cannot open %s: %s", path_.c_str(), std::strerror(errno));
    v4l2_capability cap{};
    if (xioctl(fd_.get(), VIDIOC_QUERYCAP, &cap) < 0)
      return fail("VIDIOC_QUERYCAP on %s: %s", path_.c_str(), std::strerror(errno));
    std::printf("uvc_feed: %s is '%s' (driver %s, bus %s)\n", path_.c_str(),
                reinterpret_cast<const char*>(cap.card), reinterpret_cast<const char*>(cap.driver),
                reinterpret_cast<const char*>(cap.bus_info));
    for (std::uint32_t type : {UVC_EVENT_CONNECT, UVC_EVENT_DISCONNECT, UVC_EVENT_STREAMON,
                               UVC_EVENT_STREAMOFF, UVC_EVENT_DATA, UVC_EVENT_SETUP}) {
      v4l2_event_subscription sub{};
      sub.type = type;
      if (xioctl(fd_.get(), VIDIOC_SUBSCRIBE_EVENT, &sub) < 0)
        return fail("VIDIOC_SUBSCRIBE_EVENT %u on %s: %s", type, path_.c_str(),
                    std::strerror(errno));
    }
    defaults(probe_);
    commit_ = probe_;
    return true;
  }

  // Serves events and buffers until `deadline` (monotonic ns; 0: forever).
  bool run(std::int64_t deadline) {
    for (;;) {
      int timeoutMs = -1;
      if (deadline > 0) {
        const std::int64_t left = deadline - monotonicNs();
        if (left <= 0) break;
        timeoutMs = int(left / 1'000'000) + 1;
      }
      pollfd p{fd_.get(), short(POLLPRI | (streaming_ ? POLLOUT : 0)), 0};
      if (::poll(&p, 1, timeoutMs) < 0 && errno != EINTR)
        return fail("poll: %s", std::strerror(errno));
      if ((p.revents & POLLPRI) && !event()) return false;
      if (streaming_ && (p.revents & POLLOUT) && !refill()) return false;
    }
    std::printf("uvc_feed: done: %ld buffers delivered\n", delivered_);
    return stop();
  }

 private:
  void defaults(uvc_streaming_control& c) const {
    c = {};
    c.bmHint = 1;  // dwFrameInterval is fixed
    c.bFormatIndex = 1;
    c.bFrameIndex = 1;
    c.dwFrameInterval = settings_.interval;
    c.dwMaxVideoFrameSize = settings_.width * settings_.height * 2;
    c.dwMaxPayloadTransferSize = settings_.maxPayload;
    c.dwClockFrequency = 48'000'000;
    c.bmFramingInfo = 3;  // FID and EOF bits in every payload header
    c.bPreferedVersion = 1;
    c.bMinVersion = 1;
    c.bMaxVersion = 1;
  }

  // `length` bytes of `data` for the data stage of a GET; for a SET_CUR, `data` is null and
  // `length` the bytes the host will send; negative: a stall.
  bool respond(const void* data, int length) {
    uvc_request_data r{};
    if (length > int(sizeof r.data)) return fail("a response of %d bytes does not fit", length);
    r.length = length;
    if (data && length > 0) std::memcpy(r.data, data, std::size_t(length));
    if (xioctl(fd_.get(), UVCIOC_SEND_RESPONSE, &r) < 0)
      return fail("UVCIOC_SEND_RESPONSE: %s", std::strerror(errno));
    return true;
  }
  // A protocol stall on endpoint 0: what a device answers to a request it does not support.
  bool stall() { return respond(nullptr, -EL2HLT); }

  bool setup(const usb_ctrlrequest& req) {
    const unsigned selector = req.wValue >> 8, interface = req.wIndex & 0xff;
    const unsigned length = req.wLength;
    std::printf("uvc_feed: setup type 0x%02x request 0x%02x selector %u interface %u length %u\n",
                req.bRequestType, req.bRequest, selector, interface, length);
    if ((req.bRequestType & USB_TYPE_MASK) != USB_TYPE_CLASS ||
        interface != settings_.streamingInterface ||
        (selector != UVC_VS_PROBE_CONTROL && selector != UVC_VS_COMMIT_CONTROL))
      return stall();
    uvc_streaming_control& target = selector == UVC_VS_PROBE_CONTROL ? probe_ : commit_;
    const int size = int(std::min<std::size_t>(length, sizeof(uvc_streaming_control)));
    switch (req.bRequest) {
      case UVC_SET_CUR:
        pendingSet_ = &target;
        return respond(nullptr, int(length));  // the data stage comes as UVC_EVENT_DATA
      case UVC_GET_CUR:
        return respond(&target, size);
      case UVC_GET_MIN:
      case UVC_GET_MAX:
      case UVC_GET_DEF: {
        uvc_streaming_control d;
        defaults(d);
        return respond(&d, size);
      }
      case UVC_GET_RES: {
        const uvc_streaming_control zero{};
        return respond(&zero, size);
      }
      case UVC_GET_LEN: {
        const std::uint16_t len = sizeof(uvc_streaming_control);
        return respond(&len, 2);
      }
      case UVC_GET_INFO: {
        const std::uint8_t info = 3;  // GET and SET supported
        return respond(&info, 1);
      }
      default:
        return stall();
    }
  }

  // The host's SET_CUR data: one format, one frame size, one interval exist, so whatever the host
  // asked for is answered with the only stream there is.
  bool data(const uvc_request_data& d) {
    if (!pendingSet_) return fail("UVC_EVENT_DATA without a SET_CUR before it");
    uvc_streaming_control asked{};
    std::memcpy(&asked, d.data, std::min<std::size_t>(std::size_t(d.length), sizeof asked));
    defaults(*pendingSet_);
    std::printf("uvc_feed: SET_CUR %s: format %u frame %u interval %u -> interval %u\n",
                pendingSet_ == &probe_ ? "probe" : "commit", asked.bFormatIndex, asked.bFrameIndex,
                asked.dwFrameInterval, pendingSet_->dwFrameInterval);
    const bool committed = pendingSet_ == &commit_;
    pendingSet_ = nullptr;
    return !committed || setFormat();
  }

  bool setFormat() {
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    f.fmt.pix.width = settings_.width;
    f.fmt.pix.height = settings_.height;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    f.fmt.pix.sizeimage = settings_.width * settings_.height * 2;
    if (xioctl(fd_.get(), VIDIOC_S_FMT, &f) < 0)
      return fail("VIDIOC_S_FMT YUYV %ux%u: %s", settings_.width, settings_.height,
                  std::strerror(errno));
    return true;
  }

  bool start() {
    if (streaming_) return true;
    if (!setFormat()) return false;
    v4l2_requestbuffers req{};
    req.count = 4;
    req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    req.memory = V4L2_MEMORY_MMAP;
    // usb_f_uvc's VIDIOC_REQBUFS returns the number of buffers, not 0.
    if (xioctl(fd_.get(), VIDIOC_REQBUFS, &req) < 0)
      return fail("VIDIOC_REQBUFS: %s", std::strerror(errno));
    if (req.count == 0) return fail("VIDIOC_REQBUFS gave no buffers");
    buffers_.assign(req.count, Mapped{});
    for (unsigned i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = req.type;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      if (xioctl(fd_.get(), VIDIOC_QUERYBUF, &b) < 0)
        return fail("VIDIOC_QUERYBUF %u: %s", i, std::strerror(errno));
      buffers_[i].length = b.length;
      buffers_[i].data =
          ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(), b.m.offset);
      if (buffers_[i].data == MAP_FAILED)
        return fail("mmap buffer %u: %s", i, std::strerror(errno));
      if (!queue(i)) return false;
    }
    int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    if (xioctl(fd_.get(), VIDIOC_STREAMON, &type) < 0)
      return fail("VIDIOC_STREAMON: %s", std::strerror(errno));
    streaming_ = true;
    std::printf("uvc_feed: streaming, %u buffers of %zu bytes\n", req.count, buffers_[0].length);
    return true;
  }

  bool stop() {
    if (!streaming_) return true;
    streaming_ = false;
    int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    if (xioctl(fd_.get(), VIDIOC_STREAMOFF, &type) < 0)
      return fail("VIDIOC_STREAMOFF: %s", std::strerror(errno));
    for (Mapped& m : buffers_) ::munmap(m.data, m.length);
    buffers_.clear();
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_.get(), VIDIOC_REQBUFS, &req);
    std::printf("uvc_feed: stream stopped after %ld buffers\n", delivered_);
    return true;
  }

  bool queue(unsigned index) {
    const std::size_t frame = hold_ > 0 ? std::size_t(queued_ / hold_) % frames_.size() : 0;
    const std::vector<std::uint8_t>& yuyv = frames_[frame];
    if (buffers_[index].length < yuyv.size())
      return fail("buffer %u holds %zu bytes, a frame %zu", index, buffers_[index].length,
                  yuyv.size());
    std::memcpy(buffers_[index].data, yuyv.data(), yuyv.size());
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    b.bytesused = std::uint32_t(yuyv.size());
    if (xioctl(fd_.get(), VIDIOC_QBUF, &b) < 0)
      return fail("VIDIOC_QBUF %u: %s", index, std::strerror(errno));
    ++queued_;
    return true;
  }

  bool refill() {
    for (;;) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(fd_.get(), VIDIOC_DQBUF, &b) < 0) {
        if (errno == EAGAIN) return true;
        return fail("VIDIOC_DQBUF: %s", std::strerror(errno));
      }
      if (++delivered_ % 10 == 0) std::printf("uvc_feed: %ld buffers delivered\n", delivered_);
      if (!queue(b.index)) return false;
    }
  }

  bool event() {
    v4l2_event e{};
    if (xioctl(fd_.get(), VIDIOC_DQEVENT, &e) < 0) {
      if (errno == ENOENT) return true;
      return fail("VIDIOC_DQEVENT: %s", std::strerror(errno));
    }
    uvc_event u{};
    std::memcpy(&u, e.u.data, sizeof u);
    switch (e.type) {
      case UVC_EVENT_CONNECT:
        std::printf("uvc_feed: connect, speed %d\n", int(u.speed));
        return true;
      case UVC_EVENT_DISCONNECT:
        std::printf("uvc_feed: disconnect\n");
        return stop();
      case UVC_EVENT_SETUP:
        return setup(u.req);
      case UVC_EVENT_DATA:
        return data(u.data);
      case UVC_EVENT_STREAMON:
        std::printf("uvc_feed: streamon\n");
        return start();
      case UVC_EVENT_STREAMOFF:
        std::printf("uvc_feed: streamoff\n");
        return stop();
      default:
        std::printf("uvc_feed: event 0x%x ignored\n", e.type);
        return true;
    }
  }

  std::string path_;
  StreamSettings settings_;
  std::vector<std::vector<std::uint8_t>> frames_;
  long hold_;
  UniqueFd fd_;
  uvc_streaming_control probe_{};
  uvc_streaming_control commit_{};
  uvc_streaming_control* pendingSet_ = nullptr;
  std::vector<Mapped> buffers_;
  bool streaming_ = false;
  long queued_ = 0;
  long delivered_ = 0;
};

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  using namespace syclop::board;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  // The options come first, the frames after them.
  int first = 1;
  while (first + 1 < argc && argv[first][0] == '-') first += 2;
  Options opt(first, argv, 1);
  const std::string device = opt.text("--device", "");
  StreamSettings s;
  s.width = unsigned(opt.number("--width", 768));
  s.height = unsigned(opt.number("--height", 576));
  s.interval = std::uint32_t(opt.number("--interval", 2'000'000));
  s.maxPayload = std::uint32_t(opt.number("--max-payload", 1024));
  s.streamingInterface = unsigned(opt.number("--streaming-interface", 1));
  const long hold = opt.number("--hold", 0);
  const long seconds = opt.number("--seconds", 0);
  if (!opt.ok({"--device", "--width", "--height", "--interval", "--max-payload",
               "--streaming-interface", "--hold", "--seconds"}))
    return 2;
  if (device.empty() || first >= argc)
    return fail("usage: uvc_feed --device /dev/videoN [options] FRAME.pgm..."), 2;
  std::vector<std::vector<std::uint8_t>> yuyv;
  for (int i = first; i < argc; ++i) {
    std::vector<std::uint8_t> grey;
    if (!readPgm(argv[i], s.width, s.height, grey)) return 1;
    yuyv.push_back(greyToYuyv(grey));
  }
  Feeder feeder(device, s, std::move(yuyv), hold);
  if (!feeder.open()) return 1;
  const std::int64_t deadline = seconds > 0 ? monotonicNs() + seconds * 1'000'000'000LL : 0;
  return feeder.run(deadline) ? 0 : 1;
}
