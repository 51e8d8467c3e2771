// Why a pose report is valid or not: the product's own codes, apart from any output. Each output
// maps them to its wire (the CAN protocol's Status.Reason, the UDP stream's "status" names).
#pragma once

#include <cstdint>

namespace syclop {

// Ordered by where in the pipeline the status arises.
enum class PoseStatus : std::uint8_t {
  kOk,              // pose valid
  kStarting,        // no frame yet since start-up (within the start-up grace)
  kNoFrame,         // no camera frame by the cycle deadline
  kTriggerTimeout,  // trigger edge seen, no frame followed in time
  kCameraLost,      // camera gone or stream stopped; driver resetting
  kCorruptFrame,    // frame failed its integrity checks (size, truncation)
  kTooFewPoints,    // too few landmarks extracted to localize
  kNoMatch,         // no image-base entry close enough (Hausdorff threshold)
  kAmbiguous,       // two candidate poses too close in score
  kDiverged,        // the pose refinement did not converge (or the pose is not observable)
  kHighRms,         // converged, reprojection RMS above the limit
  kOverrun,         // result older than the latency limit when it was ready
  kStopping,        // syclopd shutting down: last report
  kInternalError,   // anything else; see the syclopd log
};
inline constexpr int kPoseStatusCount = 14;

// The status's fixed name ("Ok", "NoFrame", ...), the same word as the CAN protocol's name of
// the code it maps to; "?" for a value outside the enumeration.
const char* poseStatusName(PoseStatus status);

}  // namespace syclop
