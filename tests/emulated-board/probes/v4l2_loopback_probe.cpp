// Board probe of the V4L2 path: vivid's HDMI output looped back to its HDMI capture input, mmap
// streaming on both nodes, GREY test frames written to the output and read back byte for byte.
//
// Usage: v4l2_loopback_probe [--width 768] [--height 576] [--timeout-s 30]
// Exit 0 when two different frames each came back unchanged and no other frame was captured once
// the loop was running; 1 with the reason on stderr otherwise.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "probe_util.hpp"
#include "vivid.hpp"

namespace syclop::board {
namespace {

constexpr int kStableFramesWanted = 3;

// A frame that no bug in cropping, scaling or column loss can reproduce by accident: every byte
// depends on its column and row, and the two frames differ everywhere.
std::vector<std::uint8_t> testFrame(unsigned width, unsigned height, unsigned seed) {
  std::vector<std::uint8_t> f(std::size_t{width} * height);
  for (unsigned y = 0; y < height; ++y)
    for (unsigned x = 0; x < width; ++x)
      f[std::size_t{y} * width + x] =
          static_cast<std::uint8_t>((x * 7u) ^ (y * 13u) ^ ((x >> 8) * 89u) ^ (seed * 0xA5u));
  return f;
}

// Which test frame a captured buffer holds: 0 or 1, or -1 (with the first difference from frame
// 0 in `why`) when it is neither.
int classify(const Node& node, const std::uint8_t* data,
             const std::vector<std::uint8_t> (&frames)[2], std::string& why) {
  const v4l2_pix_format& p = node.format.fmt.pix;
  for (int k = 0; k < 2; ++k) {
    bool same = true;
    for (unsigned y = 0; y < p.height && same; ++y)
      same = std::memcmp(data + std::size_t{y} * p.bytesperline,
                         frames[k].data() + std::size_t{y} * p.width, p.width) == 0;
    if (same) return k;
  }
  std::size_t differing = 0;
  std::size_t first = SIZE_MAX;
  for (unsigned y = 0; y < p.height; ++y)
    for (unsigned x = 0; x < p.width; ++x)
      if (data[std::size_t{y} * p.bytesperline + x] != frames[0][std::size_t{y} * p.width + x]) {
        ++differing;
        if (first == SIZE_MAX) first = std::size_t{y} * p.width + x;
      }
  if (first != SIZE_MAX) {
    unsigned y = first / p.width;
    unsigned x = first % p.width;
    why = "first difference from test frame 0 at column " + std::to_string(x) + ", row " +
          std::to_string(y) + ": " + std::to_string(data[std::size_t{y} * p.bytesperline + x]) +
          " instead of " + std::to_string(frames[0][first]) + "; " + std::to_string(differing) +
          " bytes differ";
  }
  return -1;
}

bool run(unsigned width, unsigned height, long timeoutS) {
  Node capture, output;
  if (!findVividNodes(capture, output) || !selectConnectors(capture, output)) return false;
  if (!setMenuControl(capture.fd.get(), "OSD Text Mode", "None") ||
      !setControl(capture.fd.get(), "Loop Video", 1))
    return false;
  if (!setFormat(output, width, height) || !setFormat(capture, width, height)) return false;
  if (!allocate(output) || !allocate(capture)) return false;

  const std::vector<std::uint8_t> frames[2] = {testFrame(width, height, 1),
                                               testFrame(width, height, 2)};
  int showing = 0;  // the test frame the output is being fed
  for (unsigned i = 0; i < output.buffers.size(); ++i) {
    fill(output, i, frames[showing].data());
    if (!queue(output, i, output.format.fmt.pix.sizeimage)) return false;
  }
  for (unsigned i = 0; i < capture.buffers.size(); ++i)
    if (!queue(capture, i, 0)) return false;
  for (Node* n : {&output, &capture}) {
    if (xioctl(n->fd.get(), VIDIOC_STREAMON, &n->type) != 0)
      return fail("VIDIOC_STREAMON on %s: %s", n->path.c_str(), std::strerror(errno));
    n->streaming = true;
  }

  // Frames captured before the first test frame comes back are vivid's own pattern; after it,
  // every frame must be one of the two test frames. Frame 1 replaces frame 0 once 0 is seen.
  int captured = 0;
  int beforeLoop = -1;
  int stable = 0;
  const std::int64_t deadline = monotonicNs() + timeoutS * 1'000'000'000;
  std::string why;
  while (stable < kStableFramesWanted) {
    const std::int64_t left = deadline - monotonicNs();
    if (left <= 0)
      return fail("timed out after %ld s: %d frames captured, %s", timeoutS, captured,
                  beforeLoop < 0 ? ("none was test frame 0; " + why).c_str()
                                 : "test frame 1 never came back");
    pollfd fds[2] = {{capture.fd.get(), POLLIN, 0}, {output.fd.get(), POLLOUT, 0}};
    if (::poll(fds, 2, static_cast<int>(left / 1'000'000) + 1) < 0 && errno != EINTR)
      return fail("poll: %s", std::strerror(errno));
    if (fds[1].revents & POLLOUT) {
      v4l2_buffer b{};
      b.type = output.type;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(output.fd.get(), VIDIOC_DQBUF, &b) == 0) {
        fill(output, b.index, frames[showing].data());
        if (!queue(output, b.index, output.format.fmt.pix.sizeimage)) return false;
      } else if (errno != EAGAIN) {
        return fail("VIDIOC_DQBUF on %s: %s", output.path.c_str(), std::strerror(errno));
      }
    }
    if (fds[0].revents & POLLIN) {
      v4l2_buffer b{};
      b.type = capture.type;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(capture.fd.get(), VIDIOC_DQBUF, &b) != 0) {
        if (errno == EAGAIN) continue;
        return fail("VIDIOC_DQBUF on %s: %s", capture.path.c_str(), std::strerror(errno));
      }
      ++captured;
      if (b.bytesused < capture.format.fmt.pix.sizeimage)
        return fail("captured frame %d holds %u bytes, not %u", captured, b.bytesused,
                    capture.format.fmt.pix.sizeimage);
      int k = classify(capture, capture.buffers[b.index].bytes(), frames, why);
      if (beforeLoop < 0 && k == 0) {
        beforeLoop = captured - 1;
        showing = 1;
      } else if (beforeLoop >= 0 && k < 0) {
        return fail("captured frame %d is neither test frame: %s", captured, why.c_str());
      }
      if (k == 1) ++stable;
      if (!queue(capture, b.index, 0)) return false;
    }
  }
  std::printf(
      "v4l2: %d frames captured: %d before the loop ran, then both test frames back "
      "byte for byte (%ux%u)\n",
      captured, beforeLoop, width, height);
  marker("METRIC v4l2_frames=%d", captured);
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  syclop::board::Options opt(argc, argv, 1);
  long width = opt.number("--width", 768);
  long height = opt.number("--height", 576);
  long timeoutS = opt.number("--timeout-s", 30);
  if (!opt.ok({"--width", "--height", "--timeout-s"})) return 2;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  return syclop::board::run(static_cast<unsigned>(width), static_cast<unsigned>(height), timeoutS)
             ? 0
             : 1;
}
