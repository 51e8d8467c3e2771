// Names of the pose statuses, for logs, status lines and the UDP stream.
#include "syclop/hal/pose_status.hpp"

namespace syclop {

const char* poseStatusName(PoseStatus status) {
  switch (status) {
    case PoseStatus::kOk:
      return "Ok";
    case PoseStatus::kStarting:
      return "Starting";
    case PoseStatus::kNoFrame:
      return "NoFrame";
    case PoseStatus::kTriggerTimeout:
      return "TriggerTimeout";
    case PoseStatus::kCameraLost:
      return "CameraLost";
    case PoseStatus::kCorruptFrame:
      return "CorruptFrame";
    case PoseStatus::kTooFewPoints:
      return "TooFewPoints";
    case PoseStatus::kNoMatch:
      return "NoMatch";
    case PoseStatus::kAmbiguous:
      return "Ambiguous";
    case PoseStatus::kDiverged:
      return "Diverged";
    case PoseStatus::kHighRms:
      return "HighRms";
    case PoseStatus::kOverrun:
      return "Overrun";
    case PoseStatus::kStopping:
      return "Stopping";
    case PoseStatus::kInternalError:
      return "InternalError";
  }
  return "?";
}

}  // namespace syclop
