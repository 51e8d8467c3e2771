// libcamera capture. States: kStreaming -(disconnect, stall)-> kBackoff -(camera back)->
// kStreaming. Requests complete on libcamera's thread and reach the loop through a fixed
// single-producer ring plus an eventfd; buffers are mapped once per configuration. The loop
// gives requests back through a second ring to the driver's requeue thread, which re-queues
// them: libcamera allocates in Request::reuse() (its set of pending buffers) and in
// Camera::queueRequest() (the message that carries the request to the pipeline's thread), and
// the loop thread must not (measured on the emulated board: 6 allocations per frame before).
#include "syclop/drivers/libcamera_camera.hpp"

#include <libcamera/libcamera.h>
#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "fd_util.hpp"
#include "syclop/drivers/pixel_format.hpp"

namespace syclop {

namespace {

constexpr int kRing = 64;  // > any buffer count: the producer can never overrun it

std::string cameraList(libcamera::CameraManager& cm) {
  std::string s;
  for (const std::shared_ptr<libcamera::Camera>& c : cm.cameras())
    s += (s.empty() ? "" : ", ") + c->id();
  return s.empty() ? "none" : s;
}

struct Mapping {
  void* addr = nullptr;
  std::size_t length = 0;
  const std::uint8_t* luma = nullptr;  // first plane
  std::size_t lumaLength = 0;          // its bytes
};

// libcamera's format for each PixelFormat; auto takes the first the camera offers, planar first
// (their luma is used in place).
struct FormatCode {
  PixelFormat format;
  const libcamera::PixelFormat& code;
};
const FormatCode kFormatCodes[] = {
    {PixelFormat::kGrey, libcamera::formats::R8},
    {PixelFormat::kNv12, libcamera::formats::NV12},
    {PixelFormat::kNv21, libcamera::formats::NV21},
    {PixelFormat::kYuv420, libcamera::formats::YUV420},
    {PixelFormat::kYvu420, libcamera::formats::YVU420},
    {PixelFormat::kYuyv, libcamera::formats::YUYV},
    {PixelFormat::kUyvy, libcamera::formats::UYVY},
};

// "NV12 640x480 1280x720; YUYV 320x240..1920x1080": the stream's formats and sizes, for the
// refusal of a configuration the camera cannot give.
std::string describeFormats(const libcamera::StreamFormats& formats) {
  std::string s;
  for (const libcamera::PixelFormat& format : formats.pixelformats()) {
    s += (s.empty() ? "" : "; ") + format.toString();
    const std::vector<libcamera::Size> sizes = formats.sizes(format);
    for (const libcamera::Size& size : sizes) s += " " + size.toString();
    if (sizes.empty()) {
      const libcamera::SizeRange range = formats.range(format);
      s += " " + range.min.toString() + ".." + range.max.toString();
    }
  }
  return s.empty() ? "no format" : s;
}

// A control's range from the camera's ControlInfoMap, in double; absent when it is not listed.
template <typename T>
ControlRange controlRange(const libcamera::ControlInfoMap& infos, const libcamera::Control<T>& id) {
  ControlRange range;
  const auto found = infos.find(id.id());
  if (found == infos.end()) return range;
  const libcamera::ControlInfo& info = found->second;
  if (info.min().isNone() || info.max().isNone()) return range;
  range.present = true;
  range.min = double(info.min().get<T>());
  range.max = double(info.max().get<T>());
  range.value = info.def().isNone() ? range.min : double(info.def().get<T>());
  return range;
}

}  // namespace

struct LibcameraCamera::Impl {
  LibcameraOptions options;
  Clock& clock;
  Log& log;
  std::unique_ptr<libcamera::CameraManager> manager;
  std::shared_ptr<libcamera::Camera> camera;
  std::string id;
  std::unique_ptr<libcamera::CameraConfiguration> config;
  std::unique_ptr<libcamera::FrameBufferAllocator> allocator;
  libcamera::Stream* stream = nullptr;
  std::vector<std::unique_ptr<libcamera::Request>> requests;
  std::vector<Mapping> maps;
  PixelLayout layout;
  std::vector<std::uint8_t> luma;  // packed formats' luma, width * height, allocated once
  ExposureRanges ranges;           // of the camera configured
  bool hasAeEnable = false;
  // The loop's last setting, carried by the requests queued after it changed: one round of the
  // ring, so that every request in flight has had it. Only then, because a request's
  // ControlList allocates when a control is set: a settled exposure costs nothing per frame.
  int requestsToCarry = 0;
  bool haveSetting = false;  // the loop has set one: a reopened camera gets it again
  ExposureSetting setting;
  UniqueFd wake;  // eventfd: libcamera thread -> loop
  std::array<int, kRing> ring{};
  // head: producer (libcamera), tail: consumer (loop)
  std::atomic<unsigned> head{0};
  std::atomic<unsigned> tail{0};
  std::atomic<bool> disconnected{false};
  // Requests given back by the loop (producer) for the requeue thread (consumer), each with the
  // exposure setting it carries, if any. `cameraMutex` is held by the requeue thread while it
  // queues and by the loop while it sets the camera up or tears it down: never in between.
  struct Give {
    int index = -1;
    bool carry = false;
    ExposureSetting setting;
  };
  std::array<Give, kRing> gives{};
  std::atomic<unsigned> giveHead{0};
  std::atomic<unsigned> giveTail{0};
  UniqueFd giveWake;  // eventfd: loop -> requeue thread
  std::mutex cameraMutex;
  std::atomic<bool> requeueFailed{false};
  std::atomic<bool> quit{false};
  pthread_t requeuer{};
  bool requeuerStarted = false;
  bool streaming = false;
  int out = -1;
  MonoNs lastFrameNs = 0;
  MonoNs backoffNs = 0;
  MonoNs retryAt = 0;
  FrameSequence sequence;
  FrameSourceCounters counters;
  char error[200] = {};

  Impl(const LibcameraOptions& o, Clock& c, Log& l) : options(o), clock(c), log(l) {}
  ~Impl() {
    if (!requeuerStarted) return;
    quit.store(true, std::memory_order_release);
    signal(giveWake.get());
    pthread_join(requeuer, nullptr);
  }

  // The requeue thread, with a small stack: the loop locks its memory (mlockall), and a default
  // 8 MiB stack would all be resident for a thread that only queues requests.
  bool startRequeuer() {
    pthread_attr_t attr;
    if (pthread_attr_init(&attr) != 0) return false;
    pthread_attr_setstacksize(&attr, 256 * 1024);
    requeuerStarted = pthread_create(&requeuer, &attr, &Impl::requeueThread, this) == 0;
    pthread_attr_destroy(&attr);
    return requeuerStarted;
  }

  static void signal(int fd) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t w = ::write(fd, &one, sizeof one);
  }

  static void* requeueThread(void* self) {
    static_cast<Impl*>(self)->requeueLoop();
    return nullptr;
  }

  // The requeue thread: reuse and queue each request the loop gave back.
  void requeueLoop() {
    while (!quit.load(std::memory_order_acquire)) {
      pollfd p{giveWake.get(), POLLIN, 0};
      if (::poll(&p, 1, -1) < 0 && errno != EINTR) return;
      std::uint64_t n = 0;
      [[maybe_unused]] const ssize_t rd = ::read(giveWake.get(), &n, sizeof n);
      const std::lock_guard<std::mutex> lock(cameraMutex);
      for (unsigned t = giveTail.load(std::memory_order_relaxed);
           t != giveHead.load(std::memory_order_acquire); ++t) {
        const Give g = gives[t % kRing];
        giveTail.store(t + 1, std::memory_order_release);
        if (!streaming || !camera) continue;
        libcamera::Request* r = requests[std::size_t(g.index)].get();
        r->reuse(libcamera::Request::ReuseBuffers);
        if (g.carry) setControls(r, g.setting);
        if (camera->queueRequest(r) < 0) {
          requeueFailed.store(true, std::memory_order_release);
          signal(wake.get());
        }
      }
    }
  }
  void fail(const char* what, int err) {
    char msg[140];
    formatError(msg, sizeof msg, what, err);
    std::snprintf(error, sizeof error, "camera %s: %s", id.c_str(), msg);
    ++counters.errors;
  }

  // libcamera's thread: hand the request over, never touch the loop's state.
  void onRequestCompleted(libcamera::Request* request) {
    if (request->status() == libcamera::Request::RequestCancelled) return;
    const unsigned h = head.load(std::memory_order_relaxed);
    ring[h % kRing] = int(request->cookie());
    head.store(h + 1, std::memory_order_release);
    signal(wake.get());
  }
  void onDisconnected() {
    disconnected.store(true, std::memory_order_release);
    signal(wake.get());
  }

  // The configured format, or the first of kFormatCodes the stream offers; false if none.
  bool wantedFormat(const libcamera::StreamFormats& formats, const FormatCode** wanted) const {
    const std::vector<libcamera::PixelFormat> offered = formats.pixelformats();
    PixelFormat asked = PixelFormat::kGrey;
    const bool automatic = !pixelFormatFromName(options.format.c_str(), &asked);
    for (const FormatCode& code : kFormatCodes) {
      if (!automatic && code.format != asked) continue;
      const bool has = std::find(offered.begin(), offered.end(), code.code) != offered.end();
      if (has || !automatic) {
        *wanted = &code;
        return true;
      }
    }
    return false;
  }

  // The camera's exposure controls, after configure(): only those it lists are ever set.
  void queryControls() {
    const libcamera::ControlInfoMap& infos = camera->controls();
    ranges = ExposureRanges{};
    ranges.exposureUs = controlRange(infos, libcamera::controls::ExposureTime);
    ranges.gain = controlRange(infos, libcamera::controls::AnalogueGain);
    hasAeEnable = infos.find(libcamera::controls::AeEnable.id()) != infos.end();
  }

  // Whether the next request queued carries the loop's setting (see requestsToCarry).
  bool takeCarry() {
    if (requestsToCarry <= 0) return false;
    --requestsToCarry;
    return true;
  }
  // `wanted` on a request about to be queued.
  void setControls(libcamera::Request* request, const ExposureSetting& wanted) const {
    libcamera::ControlList& list = request->controls();
    if (hasAeEnable) list.set(libcamera::controls::AeEnable, false);
    if (ranges.exposureUs.present) {
      const double us = std::clamp(wanted.exposureUs, ranges.exposureUs.min, ranges.exposureUs.max);
      list.set(libcamera::controls::ExposureTime, std::int32_t(std::lround(us)));
    }
    if (ranges.gain.present) {
      const double gain = std::clamp(wanted.gain, ranges.gain.min, ranges.gain.max);
      list.set(libcamera::controls::AnalogueGain, float(gain));
    }
  }

  // Acquire, configure, allocate, map, queue, start: all or nothing, error text set on failure.
  // `absent` tells a camera that is missing or busy (it may come: retried) from one that cannot
  // do what the configuration asks (it will not: refused at start-up).
  bool setUp(std::string* why, bool* absent = nullptr) {
    using namespace libcamera;
    const std::lock_guard<std::mutex> lock(cameraMutex);
    if (absent) *absent = true;
    if (options.cameraId.empty()) {
      const std::vector<std::shared_ptr<Camera>> cams = manager->cameras();
      camera = cams.empty() ? nullptr : cams.front();
      if (!camera) {
        *why = "camera: libcamera finds no camera on this system";
        return false;
      }
      id = camera->id();
    } else {
      camera = manager->get(id);
      if (!camera) {
        *why = "camera '" + id + "' not found (cameras: " + cameraList(*manager) + ")";
        return false;
      }
    }
    if (camera->acquire() < 0) {
      *why = "camera '" + id + "' is in use by another process";
      camera.reset();
      return false;
    }
    if (absent) *absent = false;
    camera->disconnected.connect(this, &Impl::onDisconnected);
    config = camera->generateConfiguration({StreamRole::Raw});
    if (!config) config = camera->generateConfiguration({StreamRole::Viewfinder});
    if (!config || config->empty()) {
      *why = "camera '" + id + "' offers no stream configuration";
      return false;
    }
    StreamConfiguration& sc = config->at(0);
    const std::string offered = describeFormats(sc.formats());
    const FormatCode* wanted = nullptr;
    if (!wantedFormat(sc.formats(), &wanted)) {
      *why =
          "camera '" + id + "' offers none of the formats syclopd reads (offers " + offered + ")";
      return false;
    }
    sc.pixelFormat = wanted->code;
    sc.size = Size(unsigned(options.width), unsigned(options.height));
    sc.bufferCount = unsigned(options.buffers);
    const libcamera::PixelFormat asked = sc.pixelFormat;
    if (config->validate() == CameraConfiguration::Invalid || sc.pixelFormat != asked ||
        sc.size != Size(unsigned(options.width), unsigned(options.height))) {
      *why = "camera '" + id + "' cannot give " + asked.toString() + " " +
             std::to_string(options.width) + "x" + std::to_string(options.height) + " (offers " +
             offered + ")";
      return false;
    }
    if (camera->configure(config.get()) < 0) {
      *why = "camera '" + id + "': configure failed";
      return false;
    }
    stream = sc.stream();
    layout.format = wanted->format;
    layout.width = options.width;
    layout.height = options.height;
    layout.stride = int(sc.stride);
    queryControls();
    allocator = std::make_unique<FrameBufferAllocator>(camera);
    if (allocator->allocate(stream) < 0) {
      *why = "camera '" + id + "': buffer allocation failed";
      return false;
    }
    const std::vector<std::unique_ptr<FrameBuffer>>& buffers = allocator->buffers(stream);
    maps.assign(buffers.size(), Mapping{});
    requests.clear();
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      const FrameBuffer::Plane& plane = buffers[i]->planes()[0];
      // Map the whole dmabuf: later planes share it at offsets (NV12, YUV420).
      std::size_t length = 0;
      for (const FrameBuffer::Plane& p : buffers[i]->planes())
        if (p.fd.get() == plane.fd.get())
          length = std::max<std::size_t>(length, p.offset + p.length);
      void* addr = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
      if (addr == MAP_FAILED) {
        *why = "camera '" + id + "': mmap of buffer " + std::to_string(i) + " failed";
        return false;
      }
      maps[i] = {addr, length, static_cast<const std::uint8_t*>(addr) + plane.offset, plane.length};
      std::unique_ptr<Request> r = camera->createRequest(i);
      if (!r || r->addBuffer(stream, buffers[i].get()) < 0) {
        *why = "camera '" + id + "': cannot create request " + std::to_string(i);
        return false;
      }
      requests.push_back(std::move(r));
    }
    camera->requestCompleted.connect(this, &Impl::onRequestCompleted);
    if (camera->start() < 0) {
      *why = "camera '" + id + "': start failed";
      return false;
    }
    if (haveSetting) requestsToCarry = int(requests.size());
    for (std::unique_ptr<Request>& r : requests) {
      if (takeCarry()) setControls(r.get(), setting);
      if (camera->queueRequest(r.get()) < 0) {
        *why = "camera '" + id + "': queueRequest failed";
        return false;
      }
    }
    streaming = true;
    disconnected = false;
    requeueFailed = false;
    sequence.restart();
    lastFrameNs = clock.now();
    backoffNs = options.backoffMinNs;
    return true;
  }

  void tearDown() {
    const std::lock_guard<std::mutex> lock(cameraMutex);
    giveTail.store(giveHead.load(std::memory_order_relaxed), std::memory_order_relaxed);
    if (camera) {
      if (streaming) camera->stop();  // cancels what is queued; the handler ignores those
      camera->requestCompleted.disconnect(this);
      camera->disconnected.disconnect(this);
    }
    streaming = false;
    for (Mapping& m : maps)
      if (m.addr != nullptr) ::munmap(m.addr, m.length);
    maps.clear();
    requests.clear();
    allocator.reset();
    config.reset();
    if (camera) camera->release();
    camera.reset();
    head = 0;
    tail = 0;
    out = -1;
  }

  void reset(MonoNs now, const char* why) {
    fail(why, 0);
    log.printf(LogLevel::kWarning, "%s; reopening in %lld ms", error,
               static_cast<long long>(backoffNs / kNsPerMs));
    tearDown();
    ++counters.resets;
    retryAt = now + backoffNs;
    backoffNs = std::min(backoffNs * 2, options.backoffMaxNs);
  }

  // What is streaming, in the log: at start-up and each time the camera is back.
  void logStreaming() {
    log.printf(LogLevel::kNotice, "camera %s: streaming %s, %zu buffers; exposure %s, gain %s",
               id.c_str(), config->at(0).toString().c_str(), requests.size(),
               ranges.exposureUs.present ? "settable" : "none",
               ranges.gain.present ? "settable" : "none");
  }

  // A request back to the requeue thread, with the loop's setting when it is to carry it.
  void requeue(int index) {
    const unsigned h = giveHead.load(std::memory_order_relaxed);
    Give& g = gives[h % kRing];
    g.index = index;
    g.carry = takeCarry();
    g.setting = setting;
    giveHead.store(h + 1, std::memory_order_release);
    signal(giveWake.get());
  }
};

Result<std::unique_ptr<LibcameraCamera>> LibcameraCamera::create(const LibcameraOptions& options,
                                                                 Clock& clock, Log& log) {
  if (options.width < 16 || options.height < 16) return Error{"camera: frame size out of range"};
  if (options.buffers < 2 || options.buffers > 32) return Error{"camera.buffers: must be 2 .. 32"};
  PixelFormat asked = PixelFormat::kGrey;
  if (options.format != "auto" && !pixelFormatFromName(options.format.c_str(), &asked)) {
    std::string names;
    for (const FormatCode& code : kFormatCodes) names += code.code.toString() + ", ";
    return Error{"camera.format '" + options.format + "': must be " + names + "or auto"};
  }
  auto impl = std::make_unique<Impl>(options, clock, log);
  impl->backoffNs = options.backoffMinNs;
  impl->luma.resize(std::size_t(options.width) * std::size_t(options.height));
  impl->wake = UniqueFd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  impl->giveWake = UniqueFd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!impl->wake.valid() || !impl->giveWake.valid()) return Error{"camera: eventfd failed"};
  if (!impl->startRequeuer()) return Error{"camera: cannot start the requeue thread"};
  impl->manager = std::make_unique<libcamera::CameraManager>();
  if (impl->manager->start() < 0) return Error{"camera: libcamera CameraManager failed to start"};
  impl->id = options.cameraId;
  std::string why;
  bool absent = false;
  if (!impl->setUp(&why, &absent)) {
    impl->tearDown();
    if (!absent) return Error{why};
    // Not plugged in (yet), or busy: the loop reports CameraLost and this retries with back-off,
    // as the V4L2 driver does for a missing device.
    impl->reset(clock.now(), why.c_str());
  } else {
    impl->logStreaming();
  }
  return std::unique_ptr<LibcameraCamera>(new LibcameraCamera(std::move(impl)));
}

LibcameraCamera::LibcameraCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LibcameraCamera::~LibcameraCamera() {
  impl_->tearDown();
  impl_->manager->stop();
}

FrameStatus LibcameraCamera::acquire(MonoNs deadline, Frame* frame) {
  Impl& s = *impl_;
  for (;;) {
    const MonoNs now = s.clock.now();
    if (!s.streaming) {
      if (now < s.retryAt) return FrameStatus::kLost;
      std::string why;  // recovery path only: allocation here is accepted (see header)
      if (!s.setUp(&why)) {
        s.reset(now, why.c_str());
        return FrameStatus::kLost;
      }
      s.logStreaming();
    }
    if (s.disconnected.load(std::memory_order_acquire)) {
      s.reset(now, "disconnected");
      return FrameStatus::kLost;
    }
    if (s.requeueFailed.load(std::memory_order_acquire)) {
      s.reset(now, "queueRequest failed");
      return FrameStatus::kLost;
    }
    if (s.out >= 0) release(Frame{{}, 0, 0, s.out});

    const unsigned tail = s.tail.load(std::memory_order_relaxed);
    if (tail == s.head.load(std::memory_order_acquire)) {
      const MonoNs stallAt = s.lastFrameNs + s.options.stallTimeoutNs;
      if (now >= stallAt) {
        s.reset(now, "no frame within the stall timeout");
        return FrameStatus::kLost;
      }
      if (now >= deadline) return FrameStatus::kTimeout;
      pollfd p{s.wake.get(), POLLIN, 0};
      const int r = ::poll(&p, 1, pollTimeoutMs(now, std::min(deadline, stallAt)));
      if (r < 0 && errno == EINTR) continue;  // a signal is not a missing frame
      std::uint64_t n = 0;
      [[maybe_unused]] const ssize_t rd = ::read(s.wake.get(), &n, sizeof n);
      continue;
    }
    const int index = s.ring[tail % kRing];
    s.tail.store(tail + 1, std::memory_order_release);
    libcamera::FrameBuffer* fb = s.requests[std::size_t(index)]->buffers().begin()->second;
    const libcamera::FrameMetadata& md = fb->metadata();
    s.lastFrameNs = now;
    frame->seq = s.sequence.next(md.sequence, &s.counters);
    // libcamera stamps with the V4L2 buffer time: CLOCK_MONOTONIC (equal to BOOTTIME on a board
    // that never suspends).
    frame->captureNs = MonoNs(md.timestamp);
    frame->slot = index;
    if (md.status != libcamera::FrameMetadata::FrameSuccess) {
      ++s.counters.corrupt;
      s.fail("frame completed with an error", 0);
      s.requeue(index);
      return FrameStatus::kCorrupt;
    }
    const Mapping& map = s.maps[std::size_t(index)];
    std::size_t bytes = map.lumaLength;
    if (!md.planes().empty() && md.planes()[0].bytesused != 0)
      bytes = std::min<std::size_t>(bytes, md.planes()[0].bytesused);
    // Planar formats are used in place; the packed ones are copied into s.luma.
    if (!lumaOf(s.layout, map.luma, bytes, s.luma.data(), &frame->image)) {
      ++s.counters.corrupt;
      s.fail("frame smaller than its format", 0);
      s.requeue(index);
      return FrameStatus::kCorrupt;
    }
    s.out = index;
    ++s.counters.frames;
    return FrameStatus::kFrame;
  }
}

void LibcameraCamera::release(const Frame& frame) {
  Impl& s = *impl_;
  if (s.out < 0 || frame.slot != s.out || !s.streaming) return;
  s.out = -1;
  s.requeue(frame.slot);
}

bool LibcameraCamera::pending() {
  const Impl& s = *impl_;
  return s.streaming &&
         s.tail.load(std::memory_order_relaxed) != s.head.load(std::memory_order_acquire);
}

int LibcameraCamera::width() const {
  return impl_->options.width;
}
int LibcameraCamera::height() const {
  return impl_->options.height;
}
FrameSourceCounters LibcameraCamera::counters() const {
  return impl_->counters;
}
const char* LibcameraCamera::lastError() const {
  return impl_->error;
}

ExposureRanges LibcameraCamera::exposureRanges() const {
  return impl_->ranges;
}

bool LibcameraCamera::setExposure(const ExposureSetting& setting) {
  // Carried by the next round of requests (release() re-queues one per frame).
  impl_->setting = setting;
  impl_->haveSetting = true;
  impl_->requestsToCarry = int(impl_->requests.size());
  return true;
}

}  // namespace syclop
