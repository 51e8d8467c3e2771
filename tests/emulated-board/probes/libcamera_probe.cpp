// What libcamera makes of the emulated board's cameras: lists every camera its camera manager
// finds (id, model, the stream formats it offers; LIBCAMERA_LOG_LEVELS=*:DEBUG names the pipeline
// handler that claimed it), then, with
// --frames N, captures N frames from the first camera in the format asked and compares the first
// plane of each with a grey PGM (--expect; YUYV: the even bytes, GREY/R8 and NV12: the Y plane).
//
// Usage: libcamera_probe [--format YUYV|NV12|R8] [--width 768] [--height 576] [--frames 0]
//                        [--expect FRAME.pgm] [--timeout-s 20]
// Exit 0 when a camera was found (and, with --frames, every frame came and matched); 1 with the
// reason on stderr otherwise.
#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "probe_util.hpp"

namespace syclop::board {
namespace {

bool readPgm(const std::string& path, unsigned width, unsigned height,
             std::vector<std::uint8_t>& grey) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  unsigned w = 0;
  unsigned h = 0;
  unsigned maxval = 0;
  in >> magic >> w >> h >> maxval;
  in.get();  // the one whitespace byte before the pixels
  if (!in || magic != "P5" || maxval != 255 || w != width || h != height)
    return fail("%s is not a %ux%u binary 8-bit PGM", path.c_str(), width, height);
  grey.resize(std::size_t(w) * h);
  in.read(reinterpret_cast<char*>(grey.data()), std::streamsize(grey.size()));
  return in.gcount() == std::streamsize(grey.size()) || fail("%s is cut", path.c_str());
}

// Completed requests, handed from libcamera's thread to the main one.
struct Completed {
  std::mutex m;
  std::condition_variable cv;
  std::vector<libcamera::Request*> done;
};

int run(const std::string& format, unsigned width, unsigned height, long frames,
        const std::string& expect, long timeoutS) {
  using namespace libcamera;
  std::vector<std::uint8_t> expected;
  if (!expect.empty() && !readPgm(expect, width, height, expected)) return 1;
  auto manager = std::make_unique<CameraManager>();
  if (manager->start() < 0) return fail("the camera manager did not start"), 1;
  const std::vector<std::shared_ptr<Camera>> cameras = manager->cameras();
  std::printf("libcamera_probe: %zu camera(s)\n", cameras.size());
  for (const std::shared_ptr<Camera>& c : cameras) {
    const auto model = c->properties().get(properties::Model);
    std::printf("libcamera_probe: camera '%s' model '%s'\n", c->id().c_str(),
                model ? model->c_str() : "?");
    std::unique_ptr<CameraConfiguration> config = c->generateConfiguration({StreamRole::Raw});
    if (!config) config = c->generateConfiguration({StreamRole::Viewfinder});
    if (!config || config->empty()) continue;
    const StreamFormats& offered = config->at(0).formats();
    for (const PixelFormat& f : offered.pixelformats())
      for (const Size& s : offered.sizes(f))
        std::printf("libcamera_probe:   offers %s %s\n", f.toString().c_str(),
                    s.toString().c_str());
  }
  if (cameras.empty()) return fail("libcamera finds no camera"), 1;
  if (frames <= 0) return 0;

  std::shared_ptr<Camera> camera = cameras.front();
  if (camera->acquire() < 0) return fail("cannot acquire '%s'", camera->id().c_str()), 1;
  std::unique_ptr<CameraConfiguration> config = camera->generateConfiguration({StreamRole::Raw});
  if (!config) config = camera->generateConfiguration({StreamRole::Viewfinder});
  StreamConfiguration& sc = config->at(0);
  sc.pixelFormat = PixelFormat::fromString(format);
  sc.size = Size(width, height);
  sc.bufferCount = 4;
  const CameraConfiguration::Status status = config->validate();
  std::printf("libcamera_probe: configuration %s (%s)\n", sc.toString().c_str(),
              status == CameraConfiguration::Valid      ? "valid"
              : status == CameraConfiguration::Adjusted ? "adjusted"
                                                        : "invalid");
  if (status == CameraConfiguration::Invalid || sc.pixelFormat.toString() != format ||
      sc.size != Size(width, height))
    return fail("the camera cannot give %s %ux%u", format.c_str(), width, height), 1;
  if (camera->configure(config.get()) < 0) return fail("configure failed"), 1;
  Stream* stream = sc.stream();
  FrameBufferAllocator allocator(camera);
  if (allocator.allocate(stream) < 0) return fail("buffer allocation failed"), 1;
  std::vector<std::unique_ptr<Request>> requests;
  for (const std::unique_ptr<FrameBuffer>& b : allocator.buffers(stream)) {
    std::unique_ptr<Request> r = camera->createRequest();
    if (!r || r->addBuffer(stream, b.get()) < 0) return fail("cannot make a request"), 1;
    requests.push_back(std::move(r));
  }
  Completed completed;
  camera->requestCompleted.connect(&completed, [&completed](Request* r) {
    std::lock_guard<std::mutex> lock(completed.m);
    completed.done.push_back(r);
    completed.cv.notify_one();
  });
  // A USB camera unplugged mid-run: libcamera's signal, printed when it comes.
  camera->disconnected.connect(&completed, [] {
    std::printf("libcamera_probe: camera disconnected at %.3f s\n", double(monotonicNs()) / 1e9);
  });
  if (camera->start() < 0) return fail("start failed"), 1;
  for (std::unique_ptr<Request>& r : requests)
    if (camera->queueRequest(r.get()) < 0) return fail("queueRequest failed"), 1;

  long got = 0;
  long matched = 0;
  const std::int64_t t0 = monotonicNs();
  while (got < frames) {
    Request* r = nullptr;
    {
      std::unique_lock<std::mutex> lock(completed.m);
      if (!completed.cv.wait_for(lock, std::chrono::seconds(timeoutS),
                                 [&] { return !completed.done.empty(); }))
        break;
      r = completed.done.front();
      completed.done.erase(completed.done.begin());
    }
    if (r->status() == Request::RequestCancelled) break;
    FrameBuffer* b = r->buffers().begin()->second;
    const FrameBuffer::Plane& plane = b->planes()[0];
    const FrameMetadata& md = b->metadata();
    void* data =
        ::mmap(nullptr, plane.offset + plane.length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
    if (data == MAP_FAILED) return fail("mmap: %s", std::strerror(errno)), 1;
    const auto* p = static_cast<const std::uint8_t*>(data) + plane.offset;
    // The grey level of each pixel: every other byte of YUYV, the Y plane otherwise.
    const std::size_t step = format == "YUYV" ? 2 : 1;
    std::size_t differ = 0;
    if (!expected.empty())
      for (std::size_t y = 0; y < height; ++y)
        for (std::size_t x = 0; x < width; ++x)
          differ += p[y * sc.stride + x * step] != expected[y * width + x];
    ::munmap(data, plane.offset + plane.length);
    ++got;
    matched += !expected.empty() && differ == 0;
    std::printf("libcamera_probe: frame %u status %d bytes %u at %.3f s%s%s\n", md.sequence,
                int(md.status), md.planes()[0].bytesused, double(monotonicNs() - t0) / 1e9,
                expected.empty() ? ""
                : differ == 0    ? ", equal to the PGM"
                                 : ", differs: ",
                expected.empty() || differ == 0 ? "" : std::to_string(differ).c_str());
    r->reuse(Request::ReuseBuffers);
    if (camera->queueRequest(r) < 0) return fail("queueRequest failed"), 1;
  }
  camera->stop();
  camera->release();
  std::printf("libcamera_probe: %ld of %ld frames, %ld equal to the PGM\n", got, frames, matched);
  if (got < frames) return fail("only %ld of %ld frames within %ld s", got, frames, timeoutS), 1;
  if (!expected.empty() && matched != got) return fail("%ld frames differ", got - matched), 1;
  return 0;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  syclop::board::Options opt(argc, argv, 1);
  const std::string format = opt.text("--format", "YUYV");
  const long width = opt.number("--width", 768);
  const long height = opt.number("--height", 576);
  const long frames = opt.number("--frames", 0);
  const long timeoutS = opt.number("--timeout-s", 20);
  const std::string expect = opt.text("--expect", "");
  if (!opt.ok({"--format", "--width", "--height", "--frames", "--expect", "--timeout-s"})) return 2;
  return syclop::board::run(format, unsigned(width), unsigned(height), frames, expect, timeoutS);
}
