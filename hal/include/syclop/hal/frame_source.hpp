// A source of 8-bit luma frames (camera driver, or recorded frames on the host) with capture
// time stamps and sequence numbers, handing out pre-allocated buffers.
#pragma once

#include <cstdint>

#include "syclop/algo/core/image.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/exposure_control.hpp"

namespace syclop {

// One captured frame, borrowed from the source until release().
struct Frame {
  ImageView image;        // 8-bit luma, width x height as configured; stride in bytes
  MonoNs captureNs = 0;   // when the frame was captured (driver time stamp), CLOCK_MONOTONIC
  std::uint32_t seq = 0;  // the source's frame counter: +1 per frame captured, so a gap of
                          // n means n frames lost before they reached us (wraps at 2^32)
  int slot = -1;          // the buffer holding it; the source's business
};

enum class FrameStatus : std::uint8_t {
  kFrame,    // `frame` holds a good frame; give it back with release()
  kTimeout,  // no frame before the deadline; the stream is (as far as the source knows) fine
  kCorrupt,  // a frame came but failed its checks (size, truncation, driver error flag); it has
             // been recycled already; `frame.seq` and `frame.captureNs` tell which one it was
  kLost,     // no device or the stream broke; the source is resetting itself (back-off) and
             // keeps answering kLost until it streams again
  kEnd,      // a finite source (a recording) has no more frames
};

const char* frameStatusName(FrameStatus status);

// What the source has seen since it was created; monotonic counters.
struct FrameSourceCounters {
  std::uint64_t frames = 0;   // good frames handed out
  std::uint64_t gaps = 0;     // frames missing from the sequence (lost before dequeue)
  std::uint64_t corrupt = 0;  // frames refused by the checks
  std::uint64_t resets = 0;   // times the device was closed and opened again
  std::uint64_t errors = 0;   // failed system calls (each one also logged)
};

// How far a frame counter moved from `last` to `now`, modulo 2^32 (a wrapping counter stays
// continuous): 1 when it did not move or jumped by more than 2^20, which is a counter that
// restarted, not 2^20 lost frames.
std::uint32_t sequenceStep(std::uint32_t last, std::uint32_t now);

// Frame::seq from a driver's own sequence numbers, the frames it skipped counted as gaps: 0 for
// the first frame, then +1 plus the skipped ones. A driver that restarted its count (a step of
// 0 or of more than 2^20) goes on by one, and so does the first frame after a reopen.
class FrameSequence {
 public:
  // The number of the frame the driver numbered `driverSeq`; `counters` tells whether any frame
  // came before (frames + corrupt) and receives the gaps.
  std::uint32_t next(std::uint32_t driverSeq, FrameSourceCounters* counters);
  // After the device was reopened: its next number starts a count of its own.
  void restart() { haveDriverSeq_ = false; }

 private:
  bool haveDriverSeq_ = false;
  std::uint32_t driverSeq_ = 0;
  std::uint32_t seq_ = 0;
};

// Contract:
// - acquire() waits at most until `deadline` (CLOCK_MONOTONIC ns) and never allocates once the
//   source is created: every buffer exists from create() on;
// - frames come out in capture order; at most one frame is out at a time: release it before the
//   next acquire() (the loop never queues frames, it drops them);
// - a source never throws and never blocks past the deadline, whatever the device does; faults
//   become kLost / kCorrupt and the source recovers on its own.
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual FrameStatus acquire(MonoNs deadline, Frame* frame) = 0;
  virtual void release(const Frame& frame) = 0;
  // Whether acquire() would return at once with a frame (good or corrupt) already captured: the
  // loop drops the older of two waiting frames instead of falling behind. Does not wait.
  virtual bool pending() = 0;

  // Frame size every good frame has, pixels.
  virtual int width() const = 0;
  virtual int height() const = 0;

  virtual FrameSourceCounters counters() const = 0;
  // The last fault in words (static or member storage: valid until the next call), "" if none.
  virtual const char* lastError() const = 0;

  // The camera's exposure time and gain, or null for a source that has none (a recording).
  virtual ExposureControl* exposureControl() { return nullptr; }
};

}  // namespace syclop
