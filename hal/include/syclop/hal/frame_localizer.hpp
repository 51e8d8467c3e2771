// The localization engine as the firmware loop sees it: one frame in, one pose (or a reason why
// not) out. The engine itself lives in algo (syclop::Localizer); an adapter implements this
// interface around it, hence the different name.
#pragma once

#include <array>
#include <cstdint>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/pose_status.hpp"

namespace syclop {

// A pose the caller believes the sensor is near: the last good one (tracking).
struct PoseHint {
  Pose<double> pose;     // cone frame in the world (SPEC §1): mm, radians
  MonoNs captureNs = 0;  // capture time of the frame it came from
};

// Where the time of one localize() call went, ns; stages an engine does not have stay 0.
enum class LocalizeStage : std::uint8_t {
  kExtract,  // landmark extraction from the frame
  kMatch,    // image-base search (Hausdorff) or tracking window
  kRefine,   // window refinement and the final least-squares solve
};
inline constexpr int kLocalizeStages = 3;

struct FrameLocalization {
  bool valid = false;
  // kOk exactly when valid; otherwise why not (TooFewPoints, NoMatch, Ambiguous, Diverged,
  // HighRms, CorruptFrame, InternalError).
  PoseStatus status = PoseStatus::kInternalError;
  Pose<double> pose;  // cone frame in the world: x y z mm, rx ry rz radians (R = Rz Ry Rx)
  // Covariance of (x y z rx ry rz): mm^2, mm rad, rad^2. Meaningful when valid.
  Mat<double, 6, 6> covariance = Mat<double, 6, 6>::Zero();
  double rmsPx = 0;      // RMS reprojection error of the inliers, pixels
  int inliers = 0;       // correspondences the solver kept
  int extracted = 0;     // landmarks found in the frame
  bool tracked = false;  // came from the tracking path (a hint was used), not a global search
  std::array<MonoNs, kLocalizeStages> stageNs{};
};

// Contract:
// - localize() never allocates and never throws: every workspace (frame buffers, the image
//   base, extraction and solver memory) exists from the adapter's create() on;
// - `frame` has the sensor's size; anything else gives kCorruptFrame;
// - `prior` null: global search over the image base; non-null: the engine may search only near
//   it (tracking) and returns invalid when the pose is not there. The caller then falls back to
//   a global search itself (unless fallsBackItself()), so an engine without tracking may ignore
//   `prior`;
// - the result depends only on the frame and the prior (no hidden state across calls), so a
//   replay is reproducible.
class FrameLocalizer {
 public:
  virtual ~FrameLocalizer() = default;

  virtual FrameLocalization localize(const ImageView& frame, const PoseHint* prior) = 0;
  // True when localize() with a prior already runs the global search after a tracking failure
  // (the caller must not repeat it).
  virtual bool fallsBackItself() const { return false; }
  // Sensor frame size the engine was built for, pixels.
  virtual int width() const = 0;
  virtual int height() const = 0;
};

}  // namespace syclop
