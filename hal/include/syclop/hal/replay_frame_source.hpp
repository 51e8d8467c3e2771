// Recorded frames (a folder of PGM/PNG files, or images in memory) played as a camera: in order,
// at a given rate, with the time stamps and sequence numbers a camera would give them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/result.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/frame_source.hpp"

namespace syclop {

struct ReplayOptions {
  std::string dir;     // folder of *.pgm / *.png, played in file-name order
  double rateHz = 25;  // frame k (by number, see below) is captured at start + k / rateHz;
                       // 0: as fast as the loop takes them
  bool loop = false;   // start over after the last frame (sequence and time go on) instead of
                       // ending with kEnd
  int width = 0;       // expected frame size, pixels; a frame of another size is corrupt.
  int height = 0;      // 0: the size of the first readable frame

  // > 0: end with kEnd after this many frames (good or corrupt; gaps in the numbering are not
  // frames), starting over as `loop` does as often as needed; 0: no count.
  std::uint64_t frames = 0;
};

// One recorded frame as loaded at start-up: its pixels, or why it is unusable.
struct ReplayEntry {
  std::uint32_t number = 0;  // from the file name's last run of digits (else its position)
  Image image;               // empty when `error` is set
  std::string error;         // the file and what is wrong (truncated, wrong size, ...)
};

// Everything is read at create(): acquire() does no I/O and no allocation. The frame number in
// a file's name is its sequence number, so missing numbers play as missing frames (a gap in the
// sequence and a pause of that many periods): "frame_0003.pgm, frame_0007.pgm" is a camera that
// lost three frames. A file that cannot be read or has the wrong size plays as a corrupt frame
// at its time.
class ReplayFrameSource final : public FrameSource {
 public:
  static Result<std::unique_ptr<ReplayFrameSource>> create(const ReplayOptions& options,
                                                           Clock& clock);
  // From frames already in memory (numbered by position); `options.dir` is ignored.
  static Result<std::unique_ptr<ReplayFrameSource>> fromEntries(std::vector<ReplayEntry> entries,
                                                                const ReplayOptions& options,
                                                                Clock& clock);

  FrameStatus acquire(MonoNs deadline, Frame* frame) override;
  void release(const Frame& frame) override;
  // A frame whose capture time has passed is waiting (never at rate 0: frames are made on demand).
  bool pending() override;
  int width() const override { return width_; }
  int height() const override { return height_; }
  FrameSourceCounters counters() const override { return counters_; }
  const char* lastError() const override { return lastError_; }

  std::size_t size() const { return entries_.size(); }

 private:
  ReplayFrameSource(std::vector<ReplayEntry> entries, const ReplayOptions& options, Clock& clock);
  MonoNs captureTime(std::size_t index, std::uint64_t round) const;

  std::vector<ReplayEntry> entries_;
  Clock& clock_;
  MonoNs periodNs_;
  bool loop_;
  std::uint64_t maxFrames_;  // 0: no count
  std::uint64_t playedFrames_ = 0;
  int width_ = 0;
  int height_ = 0;
  std::size_t next_ = 0;     // entry to play next
  std::uint64_t round_ = 0;  // completed passes over the folder (loop)
  bool started_ = false;
  MonoNs startNs_ = 0;
  bool played_ = false;        // a frame (good or corrupt) has been played
  std::uint64_t lastSeq_ = 0;  // its sequence number, for gap counting
  std::uint32_t span_ = 1;     // sequence numbers one pass covers
  FrameSourceCounters counters_;
  const char* lastError_ = "";
};

}  // namespace syclop
