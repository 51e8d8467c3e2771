// vivid's video loop, shared by the board programs that use it (v4l2_loopback_probe, vivid_feed):
// its capture and output nodes, the HDMI connector pair that loops every column, its controls
// (found by name), formats and mmap buffers.
#pragma once

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "probe_util.hpp"

namespace syclop::board {

// The board loads vivid with one HDMI input and one HDMI output (guest/init: input_types=0x3,
// output_types=0x1; Documentation/admin-guide/media/vivid.rst), the only pair that loops every
// column of a 768-pixel-wide frame. Being input 0, HDMI is also the input a capture node has
// from its creation: after the driver is unbound and bound again (the fault stage's unplug),
// syclopd may be streaming before the feeder could choose an input, which vivid then refuses.
inline constexpr unsigned kHdmiInput = 0;
inline constexpr unsigned kHdmiOutput = 0;
inline constexpr unsigned kBufferCount = 4;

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

// Finds vivid's capture and output video nodes among /dev/video*.
inline bool findVividNodes(Node& capture, Node& output) {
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

inline bool selectConnectors(Node& capture, Node& output) {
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
inline bool findControl(int fd, std::string_view name, v4l2_query_ext_ctrl& found) {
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

inline bool setControl(int fd, std::string_view name, std::int32_t value) {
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

inline bool setMenuControl(int fd, std::string_view name, std::string_view item) {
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

inline bool setFormat(Node& node, unsigned width, unsigned height) {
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

inline bool allocate(Node& node) {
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

inline bool queue(Node& node, unsigned index, std::uint32_t bytesused) {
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
inline void fill(const Node& node, unsigned index, const std::uint8_t* frame) {
  const v4l2_pix_format& p = node.format.fmt.pix;
  for (unsigned y = 0; y < p.height; ++y)
    std::memcpy(node.buffers[index].bytes() + std::size_t{y} * p.bytesperline,
                frame + std::size_t{y} * p.width, p.width);
}

}  // namespace syclop::board
