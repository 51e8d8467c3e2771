// Names of frame-source outcomes, for logs and status lines.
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

}  // namespace syclop
