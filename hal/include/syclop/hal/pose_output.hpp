// Where the loop's results go: one report per camera frame (or per cycle without one), handed to
// an output that owns its wire (the CAN bus, a UDP stream to a navigation computer, ...). The
// loop knows this interface only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "syclop/algo/core/pose.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_status.hpp"

namespace syclop {

// How a valid pose was found: the global search with no track to follow, tracking from the last
// pose, or the global search although a track was followed (the robot moved farther than
// tracking follows: picked up and put down elsewhere). The CAN status carries it (Source).
enum class PoseSource : std::uint8_t { kGlobal, kTracked, kRelocalized };
const char* poseSourceName(PoseSource source);

// What syclopd says about one camera frame, or about one cycle in which no frame came.
struct PoseReport {
  static constexpr double kNotAvailable = std::numeric_limits<double>::quiet_NaN();

  PoseStatus status = PoseStatus::kInternalError;  // kOk exactly when the pose may be used
  // Camera frames captured since start-up, minus one (gaps included): the frame this report is
  // about, or the last one seen when no frame came.
  std::uint64_t frameSeq = 0;
  bool haveFrame = false;             // a frame was localized for this report
  MonoNs captureNs = 0;               // its capture time on the monotonic clock; 0 without a frame
  double latencyMs = kNotAvailable;   // capture -> report handed to the outputs; NaN w/o frame
  double localizeMs = kNotAvailable;  // the localizer's share of it (fallback included)

  // Meaningful when valid. Cone frame in the world (SPEC §1): x y z mm, rx ry rz radians,
  // R = Rz Ry Rx.
  Pose<double> pose;
  // Covariance of (x y z rx ry rz): mm^2, mm rad, rad^2.
  Mat<double, 6, 6> covariance = Mat<double, 6, 6>::Zero();

  double reprojRmsPx = kNotAvailable;       // RMS reprojection error of the inliers; NaN w/o frame
  int inliers = 0;                          // correspondences the solver kept
  PoseSource source = PoseSource::kGlobal;  // meaningful when valid
  std::uint64_t droppedFrames = 0;          // frames captured but never reported, since start-up

  bool valid() const { return status == PoseStatus::kOk; }
  // 1-sigma of parameter i (sqrt of the covariance's diagonal): mm for 0..2, radians for 3..5;
  // NaN when that variance is negative or not finite.
  double sigma(int i) const;
};

// Contract, for every implementation:
// - publish() never blocks, never allocates and never throws: a report the transport cannot
//   take now is dropped and counted, because a stale pose is worth less than the next one;
// - poll() does the transport's housekeeping (error reports, reconnects); the loop calls it once
//   per cycle, before it waits for a frame;
// - fatalError() is empty while the output can still deliver; non-empty (one line naming the
//   output and why) when it never can again (a log file that cannot be written). The loop then
//   stops and syclopd exits with that line.
class PoseOutput {
 public:
  virtual ~PoseOutput() = default;

  virtual void publish(const PoseReport& report) = 0;
  virtual void poll(MonoNs now) = 0;
  // A few words for the status line (systemd STATUS=), e.g. "CAN bus active".
  virtual void formatState(char* out, std::size_t size) const = 0;
  // The output's counters as one log line (the SIGUSR1 report).
  virtual void report(Log& log) const = 0;
  virtual const char* fatalError() const = 0;
};

}  // namespace syclop
