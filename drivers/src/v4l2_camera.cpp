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
#include <cmath>
#include <cstdarg>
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

// The V4L2 code of each PixelFormat; auto tries them in this order: the planar ones first (their
// luma is used in place), the packed ones last (copied).
struct FormatCode {
  PixelFormat format;
  std::uint32_t fourcc;
};
constexpr FormatCode kFormatCodes[] = {
    {PixelFormat::kGrey, V4L2_PIX_FMT_GREY},     {PixelFormat::kNv12, V4L2_PIX_FMT_NV12},
    {PixelFormat::kNv21, V4L2_PIX_FMT_NV21},     {PixelFormat::kYuv420, V4L2_PIX_FMT_YUV420},
    {PixelFormat::kYvu420, V4L2_PIX_FMT_YVU420}, {PixelFormat::kYuyv, V4L2_PIX_FMT_YUYV},
    {PixelFormat::kUyvy, V4L2_PIX_FMT_UYVY},
};

// Appends printf-style text to a fixed buffer, cutting at its end (messages built without heap).
void appendf(char* out, std::size_t size, const char* format, ...)
    __attribute__((format(printf, 3, 4)));
void appendf(char* out, std::size_t size, const char* format, ...) {
  const std::size_t used = strnlen(out, size);
  if (used + 1 >= size) return;
  va_list args;
  va_start(args, format);
  std::vsnprintf(out + used, size - used, format, args);
  va_end(args);
}

// An integer control the device has and lets us set, or false.
bool queryIntegerControl(int fd, std::uint32_t id, v4l2_queryctrl* query) {
  *query = v4l2_queryctrl{};
  query->id = id;
  if (xioctl(fd, VIDIOC_QUERYCTRL, query) < 0) return false;
  if (query->flags & (V4L2_CTRL_FLAG_DISABLED | V4L2_CTRL_FLAG_READ_ONLY)) return false;
  return query->type == V4L2_CTRL_TYPE_INTEGER || query->type == V4L2_CTRL_TYPE_MENU ||
         query->type == V4L2_CTRL_TYPE_BOOLEAN;
}

// The control's value now, or its default when the driver will not say.
double currentValue(int fd, const v4l2_queryctrl& query) {
  v4l2_control control{};
  control.id = query.id;
  if (xioctl(fd, VIDIOC_G_CTRL, &control) == 0) return double(control.value);
  return double(query.default_value);
}

// `value` (device units) clamped to the control's range and rounded to its step.
std::int32_t toControlValue(const v4l2_queryctrl& query, double value) {
  const double step = query.step > 0 ? double(query.step) : 1.0;
  const double clamped = std::clamp(value, double(query.minimum), double(query.maximum));
  const double steps = std::round((clamped - double(query.minimum)) / step);
  const double rounded = double(query.minimum) + steps * step;
  return std::int32_t(std::min(rounded, double(query.maximum)));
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
  PixelFormat asked = PixelFormat::kGrey;
  if (options.format != "auto" && !pixelFormatFromName(options.format.c_str(), &asked)) {
    std::string names;
    for (const FormatCode& code : kFormatCodes)
      names += std::string(pixelFormatName(code.format)) + ", ";
    return Error{"camera.format '" + options.format + "': must be " + names + "or auto"};
  }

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
  char msg[440];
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
  PixelFormat asked = PixelFormat::kGrey;
  const bool automatic = !pixelFormatFromName(options_.format.c_str(), &asked);
  for (const FormatCode& code : kFormatCodes) {
    if (!automatic && code.format != asked) continue;
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = std::uint32_t(options_.width);
    fmt.fmt.pix.height = std::uint32_t(options_.height);
    fmt.fmt.pix.pixelformat = code.fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) continue;
    // The driver answers with what it will really do; anything but exactly this is refused.
    if (fmt.fmt.pix.pixelformat != code.fourcc || int(fmt.fmt.pix.width) != options_.width ||
        int(fmt.fmt.pix.height) != options_.height)
      continue;
    layout_.format = code.format;
    layout_.width = options_.width;
    layout_.height = options_.height;
    // A driver that leaves bytesperline 0 (allowed for some formats) packs its lines.
    layout_.stride =
        std::max(int(fmt.fmt.pix.bytesperline), minimumStride(code.format, options_.width));
    if (options_.rateHz > 0) {
      v4l2_streamparm parm{};
      parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      parm.parm.capture.timeperframe.numerator = 1000;
      parm.parm.capture.timeperframe.denominator = std::uint32_t(options_.rateHz * 1000);
      xioctl(fd_, VIDIOC_S_PARM, &parm);  // best effort: many sensors fix their rate
    }
    return true;
  }
  char offered[360] = {};
  describeOffered(offered, sizeof offered);
  char what[440];
  std::snprintf(what, sizeof what, "no %s format at %dx%d (the device offers %s)",
                automatic ? "usable" : pixelFormatName(asked), options_.width, options_.height,
                offered);
  fail(what, 0);
  return false;
}

void V4l2Camera::describeOffered(char* out, std::size_t size) {
  out[0] = '\0';
  for (std::uint32_t index = 0;; ++index) {
    v4l2_fmtdesc desc{};
    desc.index = index;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_ENUM_FMT, &desc) < 0) break;
    appendf(out, size, "%s%.4s", index ? "; " : "",
            reinterpret_cast<const char*>(&desc.pixelformat));
    for (std::uint32_t sizeIndex = 0;; ++sizeIndex) {
      v4l2_frmsizeenum frameSize{};
      frameSize.index = sizeIndex;
      frameSize.pixel_format = desc.pixelformat;
      if (xioctl(fd_, VIDIOC_ENUM_FRAMESIZES, &frameSize) < 0) break;
      if (frameSize.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        appendf(out, size, " %ux%u", frameSize.discrete.width, frameSize.discrete.height);
        continue;
      }
      // Stepwise or continuous: one range says it all.
      appendf(out, size, " %ux%u..%ux%u", frameSize.stepwise.min_width,
              frameSize.stepwise.min_height, frameSize.stepwise.max_width,
              frameSize.stepwise.max_height);
      break;
    }
  }
  // ENUM_FMT refuses nothing on a capture device that works; an empty list says the device
  // is not one.
  if (out[0] == '\0') std::snprintf(out, size, "no capture format");
}

void V4l2Camera::queryControls() {
  ranges_ = ExposureRanges{};
  exposureId_ = 0;
  gainId_ = 0;
  manualSet_ = false;
  v4l2_queryctrl query{};
  hasAutoExposure_ = queryIntegerControl(fd_, V4L2_CID_EXPOSURE_AUTO, &query);
  hasAutoGain_ = queryIntegerControl(fd_, V4L2_CID_AUTOGAIN, &query);
  if (queryIntegerControl(fd_, V4L2_CID_EXPOSURE_ABSOLUTE, &query)) {
    exposureId_ = query.id;
    exposureUnitUs_ = 100;  // exposure_absolute counts in 100 us
  } else if (queryIntegerControl(fd_, V4L2_CID_EXPOSURE, &query)) {
    exposureId_ = query.id;
    exposureUnitUs_ = 1;
    ranges_.exposureInDeviceUnits = true;
  }
  if (exposureId_ != 0) {
    ranges_.exposureUs.present = true;
    ranges_.exposureUs.min = double(query.minimum) * exposureUnitUs_;
    ranges_.exposureUs.max = double(query.maximum) * exposureUnitUs_;
    ranges_.exposureUs.value = currentValue(fd_, query) * exposureUnitUs_;
  }
  if (queryIntegerControl(fd_, V4L2_CID_GAIN, &query) ||
      queryIntegerControl(fd_, V4L2_CID_ANALOGUE_GAIN, &query)) {
    gainId_ = query.id;
    ranges_.gain.present = true;
    ranges_.gain.min = double(query.minimum);
    ranges_.gain.max = double(query.maximum);
    ranges_.gain.value = currentValue(fd_, query);
  }
}

bool V4l2Camera::setExposure(const ExposureSetting& setting) {
  setting_ = setting;
  haveSetting_ = true;
  if (fd_ < 0) return true;  // applied when the device is open again
  return applyExposure();
}

bool V4l2Camera::applyExposure() {
  if (!manualSet_) {
    // Manual exposure first: a UVC camera ignores exposure_absolute while its auto mode runs.
    v4l2_control control{};
    if (hasAutoExposure_) {
      control.id = V4L2_CID_EXPOSURE_AUTO;
      control.value = V4L2_EXPOSURE_MANUAL;
      if (xioctl(fd_, VIDIOC_S_CTRL, &control) < 0) {
        fail("setting exposure_auto to manual", errno);
        return false;
      }
    }
    if (hasAutoGain_) {
      control.id = V4L2_CID_AUTOGAIN;
      control.value = 0;
      if (xioctl(fd_, VIDIOC_S_CTRL, &control) < 0) {
        fail("turning autogain off", errno);
        return false;
      }
    }
    manualSet_ = true;
  }
  v4l2_queryctrl query{};
  if (exposureId_ != 0 && queryIntegerControl(fd_, exposureId_, &query)) {
    v4l2_control control{};
    control.id = exposureId_;
    control.value = toControlValue(query, setting_.exposureUs / exposureUnitUs_);
    if (xioctl(fd_, VIDIOC_S_CTRL, &control) < 0) {
      fail("setting the exposure", errno);
      return false;
    }
  }
  if (gainId_ != 0 && queryIntegerControl(fd_, gainId_, &query)) {
    v4l2_control control{};
    control.id = gainId_;
    control.value = toControlValue(query, setting_.gain);
    if (xioctl(fd_, VIDIOC_S_CTRL, &control) < 0) {
      fail("setting the gain", errno);
      return false;
    }
  }
  return true;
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
  queryControls();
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
  sequence_.restart();
  backoffNs_ = options_.backoffMinNs;
  log_.printf(LogLevel::kNotice,
              "camera %s: streaming %dx%d %s (%d bytes per line), %u buffers; exposure %s, gain %s",
              path.c_str(), options_.width, options_.height, pixelFormatName(layout_.format),
              layout_.stride, req.count, ranges_.exposureUs.present ? "settable" : "none",
              ranges_.gain.present ? "settable" : "none");
  error_[0] = '\0';
  // A setting from before a reset: the reopened device starts from its own defaults.
  if (haveSetting_ && !applyExposure())
    log_.printf(LogLevel::kWarning, "%s; exposure left to the device", error_);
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
    frame->seq = sequence_.next(b.sequence, &counters_);
    const bool monotonic =
        (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    frame->captureNs = monotonic ? MonoNs(b.timestamp.tv_sec) * kNsPerSecond +
                                       MonoNs(b.timestamp.tv_usec) * kNsPerUs
                                 : got;
    frame->slot = int(b.index);

    const bool truncated = b.bytesused != 0 && b.bytesused < frameBytes(layout_);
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
    const std::size_t bytes = b.bytesused != 0 ? b.bytesused : maps_[b.index].length;
    // Planar formats are used in place; the packed ones are copied into luma_.
    if (!lumaOf(layout_, base, bytes, luma_.data(), &frame->image)) {
      ++counters_.corrupt;
      fail("frame smaller than its format", 0);
      if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) {
        ++v4l2_.streamFailures;
        reset(got, "QBUF", errno);
      }
      return FrameStatus::kCorrupt;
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
