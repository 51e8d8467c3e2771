// The camera side of the emulated board's firmware and fault stages: plays recorded frames into
// vivid's video output, which vivid loops back to the capture node syclopd streams from, and
// paces the run one trigger per frame. For each frame of DIR/truth.csv, in order, it
//   1. shows the frame: every output buffer refilled with it, then `--settle` more buffers, so
//      that whatever vivid captures from then on is this frame;
//   2. with `--mark KIND`, puts the fault stage's phase marker for the frame on the bus
//      (can_raw.hpp: KIND is frame, noise, damaged or storm);
//   3. asks the host for a trigger (@@TRIGGER-WAIT <frame>; the host sends QMP system_powerdown,
//      which pulses the PL061 line syclopd's trigger watches) -- or, with `--mark storm`, for a
//      storm (@@TRIGGER-STORM <hz> <s>: edges at `--storm-hz` for `--storm-s` seconds);
//   4. waits until syclopd's group for that trigger is on the bus: a Status that is not Starting
//      or NoFrame (those come from the cycle deadline, not from an edge), then its Quality; after
//      a storm, until no such group has come for `--quiet-s` seconds.
// It reads the bus only to pace itself; the recorder (can_probe record) and the host judge it.
// The loop (vivid's HDMI input on the capture node, its controls) is set before syclopd opens
// the capture node: `--ready FILE` is created once the output streams, and syclopd may start.
//
// Usage: vivid_feed --frames DIR [--ready FILE] [--iface vcan0] [--base 0x680] [--settle 2]
//                   [--timeout-s 30] [--mark KIND] [--storm-hz 200] [--storm-s 2] [--quiet-s 3]
//   --timeout-s bounds syclopd's appearance on the bus and each frame's group.
// Exit 0 when every frame got its group (valid or not); 1 with the reason on stderr otherwise.
#include <fcntl.h>
#include <poll.h>

#include <cstdint>
#include <string>
#include <vector>

#include "can_raw.hpp"
#include "probe_util.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/truth_file.hpp"
#include "vivid.hpp"

namespace syclop::board {
namespace {

// The output node, streaming, and the frame it is being fed.
struct Feed {
  Node output;
  const std::uint8_t* showing = nullptr;
  long buffersDone = 0;  // buffers vivid has played since `showing` last changed
};

// Refills every buffer vivid has finished playing with the frame being shown.
bool refill(Feed& feed) {
  for (;;) {
    v4l2_buffer b{};
    b.type = feed.output.type;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(feed.output.fd.get(), VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN) return true;
      return fail("VIDIOC_DQBUF on %s: %s", feed.output.path.c_str(), std::strerror(errno));
    }
    fill(feed.output, b.index, feed.showing);
    if (!queue(feed.output, b.index, feed.output.format.fmt.pix.sizeimage)) return false;
    ++feed.buffersDone;
  }
}

enum class Pumped { kDone, kTimeout, kError };

// Keeps the output fed until `done(frame)` is true for a frame read from `can` (or, with no
// socket, until `feed` has played `buffers` buffers) or the deadline; kError after printing why.
template <typename Done>
Pumped pumpUntil(Feed& feed, int can, long buffers, std::int64_t deadline, Done done) {
  for (;;) {
    if (can < 0 && feed.buffersDone >= buffers) return Pumped::kDone;
    const std::int64_t left = deadline - monotonicNs();
    if (left <= 0) return Pumped::kTimeout;
    pollfd fds[2] = {{feed.output.fd.get(), POLLOUT, 0}, {can, POLLIN, 0}};
    if (::poll(fds, can >= 0 ? 2 : 1, static_cast<int>(left / 1'000'000) + 1) < 0 && errno != EINTR)
      return fail("poll: %s", std::strerror(errno)), Pumped::kError;
    if ((fds[0].revents & POLLOUT) && !refill(feed)) return Pumped::kError;
    if (can >= 0 && (fds[1].revents & POLLIN)) {
      can_frame f{};
      const Received r = receive(can, 0, f);
      if (r == Received::kBusDown) return fail("the bus went down while feeding"), Pumped::kError;
      if (r == Received::kError) return Pumped::kError;
      if (r == Received::kFrame && done(f)) return Pumped::kDone;
    }
  }
}

// pumpUntil, where the deadline passing is a failure (waiting for `what`).
template <typename Done>
bool pump(Feed& feed, int can, long buffers, std::int64_t deadline, Done done, const char* what) {
  const Pumped p = pumpUntil(feed, can, buffers, deadline, done);
  return p == Pumped::kDone || (p == Pumped::kTimeout && fail("timed out waiting for %s", what));
}

struct FeedOptions {
  std::string dir;
  std::string ready;
  std::string iface;
  unsigned baseId = 0x680;
  long settle = 2;
  long timeoutS = 30;
  bool mark = false;  // put a phase marker on the bus before each trigger
  MarkerKind kind = MarkerKind::kFrame;
  long stormHz = 200;
  long stormS = 2;
  long quietS = 3;
};

bool run(const FeedOptions& o) {
  const std::string& dir = o.dir;
  const std::string& ready = o.ready;
  const unsigned baseId = o.baseId;
  const long timeoutS = o.timeoutS;
  Result<std::vector<TruthPose>> truth = loadTruth(dir);
  if (!truth) return fail("%s", truth.error().message.c_str());
  if (truth->empty()) return fail("%s/truth.csv lists no frames", dir.c_str());
  std::vector<Image> frames;
  for (const TruthPose& t : *truth) {
    Result<Image> image = readImage(t.image);
    if (!image) return fail("%s", image.error().message.c_str());
    if (!frames.empty() &&
        (image->width() != frames[0].width() || image->height() != frames[0].height()))
      return fail("%s is %dx%d, the first frame %dx%d", t.image.c_str(), image->width(),
                  image->height(), frames[0].width(), frames[0].height());
    frames.push_back(std::move(*image));
  }
  const unsigned width = unsigned(frames[0].width());
  const unsigned height = unsigned(frames[0].height());

  // The loop is set up on the capture node, which is then left to syclopd.
  Feed feed;
  {
    Node capture;
    if (!findVividNodes(capture, feed.output) || !selectConnectors(capture, feed.output) ||
        !setMenuControl(capture.fd.get(), "OSD Text Mode", "None") ||
        !setControl(capture.fd.get(), "Loop Video", 1) ||
        // A camera's time stamp: when the exposure starts (vivid's default, the end of the
        // frame, lies up to a frame period after the buffer is delivered).
        !setMenuControl(capture.fd.get(), "Timestamp Source", "Start of Exposure"))
      return false;
  }
  Node& out = feed.output;
  if (!setFormat(out, width, height) || !allocate(out)) return false;
  feed.showing = frames[0].data();
  for (unsigned i = 0; i < out.buffers.size(); ++i) {
    fill(out, i, feed.showing);
    if (!queue(out, i, out.format.fmt.pix.sizeimage)) return false;
  }
  if (xioctl(out.fd.get(), VIDIOC_STREAMON, &out.type) != 0)
    return fail("VIDIOC_STREAMON on %s: %s", out.path.c_str(), std::strerror(errno));
  out.streaming = true;
  if (!ready.empty()) {
    UniqueFd f(::open(ready.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644));
    if (!f.valid()) return fail("cannot create %s: %s", ready.c_str(), std::strerror(errno));
  }

  UniqueFd can = openRaw(o.iface);
  if (!can.valid()) return false;
  can_filter filter{baseId, CAN_SFF_MASK & ~0x7u};  // base .. base + 7
  ::setsockopt(can.get(), SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter);
  auto isStatus = [&](const can_frame& f) { return f.can_id == baseId && f.len == 8; };
  const std::int64_t second = 1'000'000'000;
  if (!pump(feed, can.get(), 0, monotonicNs() + timeoutS * second, isStatus,
            "syclopd's first group on the bus"))
    return false;
  marker("EVENT syclopd-on-bus");

  const long showBuffers = long(out.buffers.size()) + o.settle;
  int valid = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    feed.showing = frames[k].data();
    feed.buffersDone = 0;
    if (!pump(
            feed, -1, showBuffers, monotonicNs() + timeoutS * second,
            [](const can_frame&) { return false; }, "vivid to play the frame"))
      return false;
    const int frame = (*truth)[k].frame;
    if (o.mark && !sendMarker(can.get(), o.kind, frame)) return false;
    GroupWatcher group(baseId);
    auto groupDone = [&](const can_frame& f) { return group.closes(f); };
    const std::string what = "syclopd's group for frame " + std::to_string(frame);
    if (o.kind == MarkerKind::kStorm) {
      marker("TRIGGER-STORM %ld %ld", o.stormHz, o.stormS);
      // The storm's groups: the first within the timeout, then until the bus is quiet.
      if (!pump(feed, can.get(), 0, monotonicNs() + timeoutS * second, groupDone, what.c_str()))
        return false;
      int groups = 1;
      Pumped p;
      while ((p = pumpUntil(feed, can.get(), 0, monotonicNs() + o.quietS * second, groupDone)) ==
             Pumped::kDone)
        ++groups;
      if (p == Pumped::kError) return false;
      std::printf("feed: frame %d: %d groups under the storm\n", frame, groups);
      continue;
    }
    marker("TRIGGER-WAIT %d", frame);
    if (!pump(feed, can.get(), 0, monotonicNs() + timeoutS * second, groupDone, what.c_str()))
      return false;
    const int reason = group.reason();
    std::printf("feed: frame %d: group with reason %d\n", frame, reason);
    if (reason == 0 && valid++ == 0) marker("EVENT first-valid-pose");
  }
  std::printf("feed: %zu frames played, %d valid groups\n", frames.size(), valid);
  return true;
}

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  using syclop::board::fail;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  syclop::board::Options opt(argc, argv, 1);
  syclop::board::FeedOptions o;
  o.dir = opt.text("--frames", "");
  o.iface = opt.text("--iface", "vcan0");
  o.ready = opt.text("--ready", "");
  const long base = opt.number("--base", 0x680);
  o.settle = opt.number("--settle", 2);
  o.timeoutS = opt.number("--timeout-s", 30);
  const std::string mark = opt.text("--mark", "");
  o.stormHz = opt.number("--storm-hz", 200);
  o.stormS = opt.number("--storm-s", 2);
  o.quietS = opt.number("--quiet-s", 3);
  if (!opt.ok({"--frames", "--ready", "--iface", "--base", "--settle", "--timeout-s", "--mark",
               "--storm-hz", "--storm-s", "--quiet-s"}))
    return 2;
  if (o.dir.empty()) return fail("--frames DIR is required"), 2;
  if (base < 0 || base > 0x7F9 || o.settle < 0 || o.timeoutS <= 0 || o.stormHz <= 0 ||
      o.stormS <= 0 || o.quietS <= 0)
    return fail("--base must be 0 .. 0x7F9, --settle >= 0, the times and rates > 0"), 2;
  o.baseId = unsigned(base);
  o.mark = !mark.empty();
  if (o.mark && !syclop::board::markerKindByName(mark, o.kind))
    return fail("--mark '%s' is not one of frame, noise, damaged, storm", mark.c_str()), 2;
  return syclop::board::run(o) ? 0 : 1;
}
