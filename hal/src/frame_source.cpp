// Names of frame-source outcomes, for logs and status lines, and the frame numbering of drivers.
#include "syclop/hal/frame_source.hpp"

namespace syclop {

const char* frameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kFrame:
      return "frame";
    case FrameStatus::kTimeout:
      return "timeout";
    case FrameStatus::kCorrupt:
      return "corrupt";
    case FrameStatus::kLost:
      return "lost";
    case FrameStatus::kEnd:
      return "end";
  }
  return "?";
}

std::uint32_t sequenceStep(std::uint32_t last, std::uint32_t now) {
  const std::uint32_t step = now - last;
  return step == 0 || step > (1u << 20) ? 1 : step;
}

std::uint32_t FrameSequence::next(std::uint32_t driverSeq, FrameSourceCounters* counters) {
  if (haveDriverSeq_) {
    const std::uint32_t step = sequenceStep(driverSeq_, driverSeq);
    counters->gaps += step - 1;
    seq_ += step;
  } else if (counters->frames + counters->corrupt > 0) {
    seq_ += 1;  // the first frame after a reopen continues our own count
  }
  haveDriverSeq_ = true;
  driverSeq_ = driverSeq;
  return seq_;
}

}  // namespace syclop
