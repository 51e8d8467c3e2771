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

namespace syclop::board {
namespace {

// vivid's fixed numbering (Documentation/admin-guide/media/vivid.rst): input 3 and output 1 are
// its HDMI connectors, the only pair that loops every column of a 768-pixel-wide frame.
constexpr unsigned kHdmiInput = 3;
constexpr unsigned kHdmiOutput = 1;
constexpr unsigned kBufferCount = 4;
constexpr int kStableFramesWanted = 3;

// One mmap'ed driver buffer; unmapped when it goes out of scope.
class Mapping {
 public:
  Mapping(void* addr, std::size_t length) : addr_(addr), length_(length) {}
  Mapping(Mapping&& o) noexcept : addr_(std::exchange(o.addr_, MAP_FAILED)), length_(o.length_) {}
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  Mapping& operator=(Mapping&&) = delete;
  ~Mapping() {
    if (addr_ != MAP_FAILED) ::munmap(addr_, length_);
  }
  std::uint8_t* bytes() const { return static_cast<std::uint8_t*>(addr_); }
  std::size_t length() const { return length_; }

 private:
  void* addr_;
  std::size_t length_;
};

// One vivid node streaming through mmap buffers; streaming stops and buffers are freed on scope
// exit.
struct Node {
  std::string path;
  UniqueFd fd;
  v4l2_buf_type type{};
  v4l2_format format{};
  std::vector<Mapping> buffers;
  bool streaming = false;

  ~Node() {
    if (!fd.valid()) return;
    if (streaming) xioctl(fd.get(), VIDIOC_STREAMOFF, &type);
    buffers.clear();
    v4l2_requestbuffers none{};
    none.type = type;
    none.memory = V4L2_MEMORY_MMAP;
    xioctl(fd.get(), VIDIOC_REQBUFS, &none);
  }
};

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

// Finds vivid's capture and output video nodes among /dev/video*.
bool findVividNodes(Node& capture, Node& output) {
  for (int i = 0; i < 64; ++i) {
    std::string path = "/dev/video" + std::to_string(i);
    UniqueFd fd(::open(path.c_str(), O_RDWR | O_NONBLOCK));
    if (!fd.valid()) continue;
    v4l2_capability cap{};
    if (xioctl(fd.get(), VIDIOC_QUERYCAP, &cap) != 0) continue;
    if (std::string_view(reinterpret_cast<const char*>(cap.driver)) != "vivid") continue;
    std::uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) && !capture.fd.valid()) {
      capture.path = path;
      capture.fd = std::move(fd);
      capture.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    } else if ((caps & V4L2_CAP_VIDEO_OUTPUT) && !output.fd.valid()) {
      output.path = path;
      output.fd = std::move(fd);
      output.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    }
  }
  if (!capture.fd.valid() || !output.fd.valid())
    return fail("no vivid %s node among /dev/video* (is vivid loaded with node_types=0x101?)",
                capture.fd.valid() ? "video output" : "video capture");
  std::printf("v4l2: capture %s, output %s\n", capture.path.c_str(), output.path.c_str());
  return true;
}

bool selectConnectors(Node& capture, Node& output) {
  v4l2_input in{};
  in.index = kHdmiInput;
  if (xioctl(capture.fd.get(), VIDIOC_ENUMINPUT, &in) != 0)
    return fail("%s has no input %u: %s", capture.path.c_str(), kHdmiInput, std::strerror(errno));
  int index = kHdmiInput;
  if (xioctl(capture.fd.get(), VIDIOC_S_INPUT, &index) != 0)
    return fail("VIDIOC_S_INPUT %u: %s", kHdmiInput, std::strerror(errno));
  v4l2_output out{};
  out.index = kHdmiOutput;
  if (xioctl(output.fd.get(), VIDIOC_ENUMOUTPUT, &out) != 0)
    return fail("%s has no output %u: %s", output.path.c_str(), kHdmiOutput, std::strerror(errno));
  index = kHdmiOutput;
  if (xioctl(output.fd.get(), VIDIOC_S_OUTPUT, &index) != 0)
    return fail("VIDIOC_S_OUTPUT %u: %s", kHdmiOutput, std::strerror(errno));
  std::printf("v4l2: input %u '%s', output %u '%s'\n", kHdmiInput,
              reinterpret_cast<const char*>(in.name), kHdmiOutput,
              reinterpret_cast<const char*>(out.name));
  return true;
}

// vivid's own controls have no fixed public IDs; they are found by the names the driver gives.
bool findControl(int fd, std::string_view name, v4l2_query_ext_ctrl& found) {
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (xioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (name == q.name) {
      found = q;
      return true;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return false;
}

bool setControl(int fd, std::string_view name, std::int32_t value) {
  v4l2_query_ext_ctrl q{};
  if (!findControl(fd, name, q)) return fail("no control '%.*s'", int(name.size()), name.data());
  v4l2_ext_control c{};
  c.id = q.id;
  c.value = value;
  v4l2_ext_controls cs{};
  cs.which = V4L2_CTRL_WHICH_CUR_VAL;
  cs.count = 1;
  cs.controls = &c;
  if (xioctl(fd, VIDIOC_S_EXT_CTRLS, &cs) != 0)
    return fail("setting '%s' to %d: %s", q.name, value, std::strerror(errno));
  c.value = -1;
  if (xioctl(fd, VIDIOC_G_EXT_CTRLS, &cs) != 0 || c.value != value)
    return fail("control '%s' reads back %d, not %d", q.name, c.value, value);
  std::printf("v4l2: control '%s' = %d\n", q.name, value);
  return true;
}

bool setMenuControl(int fd, std::string_view name, std::string_view item) {
  v4l2_query_ext_ctrl q{};
  if (!findControl(fd, name, q)) return fail("no control '%.*s'", int(name.size()), name.data());
  for (std::int64_t i = q.minimum; i <= q.maximum; ++i) {
    v4l2_querymenu m{};
    m.id = q.id;
    m.index = static_cast<std::uint32_t>(i);
    if (xioctl(fd, VIDIOC_QUERYMENU, &m) == 0 && item == reinterpret_cast<const char*>(m.name))
      return setControl(fd, name, static_cast<std::int32_t>(i));
  }
  return fail("control '%s' has no menu item '%.*s'", q.name, int(item.size()), item.data());
}

bool setFormat(Node& node, unsigned width, unsigned height) {
  v4l2_format& f = node.format;
  f = {};
  f.type = node.type;
  if (xioctl(node.fd.get(), VIDIOC_G_FMT, &f) != 0)
    return fail("VIDIOC_G_FMT on %s: %s", node.path.c_str(), std::strerror(errno));
  f.fmt.pix.width = width;
  f.fmt.pix.height = height;
  f.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  f.fmt.pix.bytesperline = 0;
  if (xioctl(node.fd.get(), VIDIOC_S_FMT, &f) != 0)
    return fail("VIDIOC_S_FMT GREY %ux%u on %s: %s", width, height, node.path.c_str(),
                std::strerror(errno));
  const v4l2_pix_format& p = f.fmt.pix;
  if (p.width != width || p.height != height || p.pixelformat != V4L2_PIX_FMT_GREY)
    return fail("%s took GREY %ux%u as fourcc 0x%08x %ux%u", node.path.c_str(), width, height,
                p.pixelformat, p.width, p.height);
  std::printf("v4l2: %s GREY %ux%u, %u bytes per line, %u bytes, field %u\n", node.path.c_str(),
              p.width, p.height, p.bytesperline, p.sizeimage, p.field);
  return true;
}

bool allocate(Node& node) {
  v4l2_requestbuffers rb{};
  rb.count = kBufferCount;
  rb.type = node.type;
  rb.memory = V4L2_MEMORY_MMAP;
  if (xioctl(node.fd.get(), VIDIOC_REQBUFS, &rb) != 0 || rb.count < 2)
    return fail("VIDIOC_REQBUFS mmap on %s: %s (%u buffers)", node.path.c_str(),
                std::strerror(errno), rb.count);
  for (unsigned i = 0; i < rb.count; ++i) {
    v4l2_buffer b{};
    b.type = node.type;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(node.fd.get(), VIDIOC_QUERYBUF, &b) != 0)
      return fail("VIDIOC_QUERYBUF %u on %s: %s", i, node.path.c_str(), std::strerror(errno));
    void* addr =
        ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, node.fd.get(), b.m.offset);
    if (addr == MAP_FAILED)
      return fail("mmap of buffer %u on %s: %s", i, node.path.c_str(), std::strerror(errno));
    node.buffers.emplace_back(addr, b.length);
  }
  return true;
}

bool queue(Node& node, unsigned index, std::uint32_t bytesused) {
  v4l2_buffer b{};
  b.type = node.type;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  b.bytesused = bytesused;
  b.field = node.format.fmt.pix.field;
  if (xioctl(node.fd.get(), VIDIOC_QBUF, &b) != 0)
    return fail("VIDIOC_QBUF %u on %s: %s", index, node.path.c_str(), std::strerror(errno));
  return true;
}

// Copies a packed frame into a driver buffer of the node's line pitch.
void fill(const Node& node, unsigned index, const std::vector<std::uint8_t>& frame) {
  const v4l2_pix_format& p = node.format.fmt.pix;
  for (unsigned y = 0; y < p.height; ++y)
    std::memcpy(node.buffers[index].bytes() + std::size_t{y} * p.bytesperline,
                frame.data() + std::size_t{y} * p.width, p.width);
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
  std::size_t differing = 0, first = SIZE_MAX;
  for (unsigned y = 0; y < p.height; ++y)
    for (unsigned x = 0; x < p.width; ++x)
      if (data[std::size_t{y} * p.bytesperline + x] != frames[0][std::size_t{y} * p.width + x]) {
        ++differing;
        if (first == SIZE_MAX) first = std::size_t{y} * p.width + x;
      }
  if (first != SIZE_MAX) {
    unsigned y = first / p.width, x = first % p.width;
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
    fill(output, i, frames[showing]);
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
  int captured = 0, beforeLoop = -1, stable = 0;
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
        fill(output, b.index, frames[showing]);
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
  long width = opt.number("--width", 768), height = opt.number("--height", 576);
  long timeoutS = opt.number("--timeout-s", 30);
  if (!opt.ok({"--width", "--height", "--timeout-s"})) return 2;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  return syclop::board::run(static_cast<unsigned>(width), static_cast<unsigned>(height), timeoutS)
             ? 0
             : 1;
}
