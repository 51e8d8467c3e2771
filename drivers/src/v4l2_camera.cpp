// V4L2 capture. State machine: kClosed -(open, negotiate, map, stream)-> kStreaming -(ENODEV,
// error, stall)-> kBackoff -(delay, doubling)-> kClosed. Every state has a way out on a timer,
// every failure kind its counter, and acquire() never waits past its deadline.
#include "syclop/drivers/v4l2_camera.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "fd_util.hpp"

namespace syclop {

namespace {

constexpr int kMaxBuffers = 32;  // what REQBUFS may hand back, mapped without reallocating
constexpr int kMaxVideoNodes = 64;

bool cardMatches(const v4l2_capability& cap, const std::string& card) {
  const std::size_t n = strnlen(reinterpret_cast<const char*>(cap.card), sizeof cap.card);
  return card.size() == n && std::memcmp(cap.card, card.data(), n) == 0;
}

std::uint32_t captureCaps(const v4l2_capability& cap) {
  return (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
}

// Bytes a complete frame of `fourcc` occupies.
std::uint32_t frameBytes(std::uint32_t fourcc, std::uint32_t bytesPerLine, int height) {
  const std::uint32_t plane = bytesPerLine * std::uint32_t(height);
  return fourcc == V4L2_PIX_FMT_NV12 ? plane + plane / 2 : plane;
}

}  // namespace

Result<std::unique_ptr<V4l2Camera>> V4l2Camera::create(const V4l2Options& options, Clock& clock,
                                                       Log& log) {
  if (options.device.empty() && options.card.empty())
    return Error{"camera.device: a device path or a card name is needed"};
  if (options.width < 16 || options.height < 16)
    return Error{"camera: frame size " + std::to_string(options.width) + "x" +
                 std::to_string(options.height) + " out of range"};
  if (options.buffers < 2 || options.buffers > kMaxBuffers)
    return Error{"camera.buffers: must be 2 .. " + std::to_string(kMaxBuffers)};
  const std::string& f = options.format;
  if (f != "auto" && f != "GREY" && f != "YUYV" && f != "NV12")
    return Error{"camera.format '" + f + "': must be GREY, YUYV, NV12 or auto"};

  std::unique_ptr<V4l2Camera> cam(new V4l2Camera(options, clock, log));
  const MonoNs now = clock.now();
  if (!cam->open(now)) {
    // A camera that is there but cannot deliver is a configuration error; one not plugged in
    // yet is a fault the loop reports (CameraLost) while we keep trying.
    if (cam->v4l2_.formatFailures > 0) return Error{cam->error_};
    log.printf(LogLevel::kWarning, "%s; retrying", cam->error_);
    cam->reset(now, nullptr, 0);
  }
  return cam;
}

V4l2Camera::V4l2Camera(const V4l2Options& options, Clock& clock, Log& log)
    : options_(options), clock_(clock), log_(log), backoffNs_(options.backoffMinNs) {
  maps_.resize(kMaxBuffers);
  luma_.resize(std::size_t(options.width) * std::size_t(options.height));
}

V4l2Camera::~V4l2Camera() {
  closeDevice();
}

void V4l2Camera::fail(const char* what, int err) {
  char msg[120];
  formatError(msg, sizeof msg, what, err);
  const char* dev = options_.device.empty() ? options_.card.c_str() : options_.device.c_str();
  std::snprintf(error_, sizeof error_, "camera %s: %s", dev, msg);
  ++counters_.errors;
}

std::string V4l2Camera::resolveDevice() const {
  if (!options_.device.empty()) return options_.device;
  for (int i = 0; i < kMaxVideoNodes; ++i) {
    char path[32];
    std::snprintf(path, sizeof path, "/dev/video%d", i);
    UniqueFd fd(::open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC));
    if (!fd.valid()) continue;
    v4l2_capability cap{};
    if (xioctl(fd.get(), VIDIOC_QUERYCAP, &cap) == 0 && cardMatches(cap, options_.card) &&
        (captureCaps(cap) & V4L2_CAP_VIDEO_CAPTURE))
      return path;
  }
  return "";
}

bool V4l2Camera::negotiate() {
  static constexpr std::uint32_t kAuto[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_NV12,
                                            V4L2_PIX_FMT_YUYV};
  std::uint32_t wanted[3];
  int n = 0;
  if (options_.format == "auto") {
    for (std::uint32_t f : kAuto) wanted[n++] = f;
  } else {
    wanted[n++] =
        v4l2_fourcc(options_.format[0], options_.format[1], options_.format[2], options_.format[3]);
  }
  for (int i = 0; i < n; ++i) {
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = std::uint32_t(options_.width);
    fmt.fmt.pix.height = std::uint32_t(options_.height);
    fmt.fmt.pix.pixelformat = wanted[i];
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) continue;
    // The driver answers with what it will really do; anything but exactly this is refused.
    if (fmt.fmt.pix.pixelformat != wanted[i] || int(fmt.fmt.pix.width) != options_.width ||
        int(fmt.fmt.pix.height) != options_.height)
      continue;
    fourcc_ = wanted[i];
    bytesPerLine_ = std::max(fmt.fmt.pix.bytesperline, std::uint32_t(options_.width) *
                                                           (fourcc_ == V4L2_PIX_FMT_YUYV ? 2 : 1));
    sizeImage_ = frameBytes(fourcc_, bytesPerLine_, options_.height);
    if (options_.rateHz > 0) {
      v4l2_streamparm parm{};
      parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      parm.parm.capture.timeperframe.numerator = 1000;
      parm.parm.capture.timeperframe.denominator = std::uint32_t(options_.rateHz * 1000);
      xioctl(fd_, VIDIOC_S_PARM, &parm);  // best effort: many sensors fix their rate
    }
    return true;
  }
  char what[96];
  std::snprintf(what, sizeof what, "no %s format at %dx%d", options_.format.c_str(), options_.width,
                options_.height);
  fail(what, 0);
  return false;
}

bool V4l2Camera::open(MonoNs now) {
  const std::string path = resolveDevice();
  if (path.empty()) {
    ++v4l2_.openFailures;
    fail("no video device with this card name", ENODEV);
    return false;
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    ++v4l2_.openFailures;
    fail("open", errno);
    return false;
  }
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0 || !(captureCaps(cap) & V4L2_CAP_VIDEO_CAPTURE) ||
      !(captureCaps(cap) & V4L2_CAP_STREAMING)) {
    ++v4l2_.formatFailures;
    fail("not a streaming single-planar capture device", errno);
    closeDevice();
    return false;
  }
  if (!negotiate()) {
    ++v4l2_.formatFailures;
    closeDevice();
    return false;
  }
  v4l2_requestbuffers req{};
  req.count = std::uint32_t(options_.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2 || req.count > kMaxBuffers) {
    ++v4l2_.formatFailures;
    fail("REQBUFS", errno);
    closeDevice();
    return false;
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) {
      ++v4l2_.formatFailures;
      fail("QUERYBUF", errno);
      closeDevice();
      return false;
    }
    void* addr = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (addr == MAP_FAILED) {
      ++v4l2_.formatFailures;
      fail("mmap", errno);
      closeDevice();
      return false;
    }
    maps_[i] = {addr, b.length};
    if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) {
      ++v4l2_.streamFailures;
      fail("QBUF", errno);
      closeDevice();
      return false;
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) {
    ++v4l2_.streamFailures;
    fail("STREAMON", errno);
    closeDevice();
    return false;
  }
  state_ = State::kStreaming;
  lastFrameNs_ = now;
  haveSeq_ = false;
  backoffNs_ = options_.backoffMinNs;
  log_.printf(LogLevel::kNotice, "camera %s: streaming %dx%d %.4s, %u buffers", path.c_str(),
              options_.width, options_.height, reinterpret_cast<const char*>(&fourcc_), req.count);
  error_[0] = '\0';
  return true;
}

void V4l2Camera::closeDevice() {
  if (fd_ >= 0) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  for (Mapping& m : maps_) {
    if (m.addr != nullptr) ::munmap(m.addr, m.length);
    m = {};
  }
  if (fd_ >= 0) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_, VIDIOC_REQBUFS, &req);  // count 0 frees the kernel's buffers
    ::close(fd_);
  }
  fd_ = -1;
  out_ = -1;
  state_ = State::kClosed;
}

void V4l2Camera::reset(MonoNs now, const char* why, int err) {
  if (why != nullptr) {
    fail(why, err);
    log_.printf(LogLevel::kWarning, "%s; closing, reopen in %lld ms", error_,
                static_cast<long long>(backoffNs_ / kNsPerMs));
  }
  if (fd_ >= 0) ++counters_.resets;
  closeDevice();
  state_ = State::kBackoff;
  retryAt_ = now + backoffNs_;
  backoffNs_ = std::min(backoffNs_ * 2, options_.backoffMaxNs);
}

FrameStatus V4l2Camera::acquire(MonoNs deadline, Frame* frame) {
  for (;;) {
    const MonoNs now = clock_.now();
    if (state_ == State::kBackoff) {
      if (now < retryAt_) return FrameStatus::kLost;
      state_ = State::kClosed;
    }
    if (state_ == State::kClosed) {
      if (!open(now)) {
        reset(now, nullptr, 0);
        return FrameStatus::kLost;
      }
    }
    if (out_ >= 0) release(Frame{{}, 0, 0, out_});  // the contract says released; be safe

    const MonoNs stallAt = lastFrameNs_ + options_.stallTimeoutNs;
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, pollTimeoutMs(now, std::min(deadline, stallAt)));
    if (r < 0) {
      if (errno == EINTR) continue;  // a signal (SIGUSR1 report) is not a missing frame
      ++v4l2_.streamFailures;
      reset(clock_.now(), "poll", errno);
      return FrameStatus::kLost;
    }
    if (r == 0) {
      const MonoNs t = clock_.now();
      if (t >= stallAt) {
        ++v4l2_.stalls;
        reset(t, "no frame within the stall timeout", 0);
        return FrameStatus::kLost;
      }
      if (t >= deadline) return FrameStatus::kTimeout;
      continue;
    }

    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
      const int err = errno;
      if (err == EAGAIN) {
        if (clock_.now() >= deadline) return FrameStatus::kTimeout;
        continue;
      }
      if (err == ENODEV)
        ++v4l2_.unplugs;
      else
        ++v4l2_.streamFailures;
      reset(clock_.now(), err == ENODEV ? "unplugged" : "DQBUF", err);
      return FrameStatus::kLost;
    }

    const MonoNs got = clock_.now();
    lastFrameNs_ = got;
    std::uint32_t step = 1;
    if (haveSeq_) {
      step = b.sequence - lastDriverSeq_;
      if (step == 0 || step > (1u << 20)) step = 1;  // a driver that restarted its count
      counters_.gaps += step - 1;
      seq_ += step;
    } else if (counters_.frames + counters_.corrupt > 0) {
      seq_ += 1;  // first frame after a reset: continue our own count
    }
    haveSeq_ = true;
    lastDriverSeq_ = b.sequence;
    frame->seq = seq_;
    const bool monotonic =
        (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    frame->captureNs = monotonic ? MonoNs(b.timestamp.tv_sec) * kNsPerSecond +
                                       MonoNs(b.timestamp.tv_usec) * kNsPerUs
                                 : got;
    frame->slot = int(b.index);

    const bool truncated = b.bytesused != 0 && b.bytesused < sizeImage_;
    if ((b.flags & V4L2_BUF_FLAG_ERROR) || truncated || b.index >= maps_.size() ||
        maps_[b.index].addr == nullptr) {
      ++counters_.corrupt;
      fail(truncated ? "truncated frame" : "frame flagged as bad by the driver", 0);
      if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) {
        ++v4l2_.streamFailures;
        reset(got, "QBUF", errno);
      }
      return FrameStatus::kCorrupt;
    }

    const auto* base = static_cast<const std::uint8_t*>(maps_[b.index].addr);
    if (fourcc_ == V4L2_PIX_FMT_YUYV) {
      // Y0 U Y1 V: every other byte is luma.
      for (int j = 0; j < options_.height; ++j) {
        const std::uint8_t* src = base + std::size_t(j) * bytesPerLine_;
        std::uint8_t* dst = luma_.data() + std::size_t(j) * std::size_t(options_.width);
        for (int i = 0; i < options_.width; ++i) dst[i] = src[2 * i];
      }
      frame->image = {luma_.data(), options_.width, options_.height, options_.width};
    } else {
      // GREY, and NV12's first plane, are the luma image itself: no copy.
      frame->image = {base, options_.width, options_.height, int(bytesPerLine_)};
    }
    out_ = int(b.index);
    ++counters_.frames;
    return FrameStatus::kFrame;
  }
}

void V4l2Camera::release(const Frame& frame) {
  if (out_ < 0 || frame.slot != out_ || fd_ < 0) return;
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = std::uint32_t(out_);
  out_ = -1;
  if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) {
    ++v4l2_.streamFailures;
    reset(clock_.now(), "QBUF", errno);
  }
}

bool V4l2Camera::pending() {
  if (state_ != State::kStreaming || fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, 0) == 1 && (p.revents & POLLIN);
}

}  // namespace syclop
