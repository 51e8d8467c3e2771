// Spatial localization (SPEC §7): the six pose parameters from 2-D/3-D landmark matches by a
// robust Levenberg-Marquardt with analytic Jacobians, on fixed-size matrices and without heap.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Most matches one solve takes; the paper uses twelve landmarks (SPEC §7).
inline constexpr int kMaxCorrespondences = 32;

// One matched landmark.
struct Correspondence {
  Vec2<double> pixel;  // observed, pixels, image frame (SPEC §2)
  Vec3<double> world;  // landmark, mm, world frame
};

// Which forward projection the residuals use. The virtual-point model (SPEC §3) is cheaper but
// off by ~2 mm for the paper's sensor; the exact model (SPEC §4) is the one for millimetres.
enum class ProjectionModel : std::uint8_t { kVirtual, kExact };

// Loss on the squared residual norm s = |r|^2 (px^2) of one point, scale delta (px):
//   squared rho = s;  Huber rho = s (s <= delta^2), 2 delta sqrt(s) - delta^2 (beyond);
//   Cauchy rho = delta^2 log(1 + s / delta^2).
enum class RobustLoss : std::uint8_t { kSquared, kHuber, kCauchy };

struct PoseSolverOptions {
  ProjectionModel model = ProjectionModel::kExact;
  RobustLoss loss = RobustLoss::kHuber;
  double lossScalePx = 1.0;  // delta of the loss, pixels

  // Levenberg-Marquardt. One iteration is one trial step (one evaluation), accepted or not.
  int maxIterations = 50;
  double initialDamping = 1e-4;  // mu_0, relative to diag(J^T W J) (Marquardt scaling)
  // Stops. The first two are in pixels so that millimetres and radians need no relative weights:
  // the gradient scaled by diag(J^T W J)^-1/2, and the change |W^1/2 J h| a step predicts in the
  // residuals. The third is relative: the cost decrease the next step predicts, over the cost.
  double gradientTolerance = 1e-9;
  double stepTolerancePx = 1e-9;
  double costTolerance = 1e-8;
  // After a robust solve that left outliers, solve again on the inliers alone (repeated, at
  // most three times, until the inlier set settles), so that the outliers pull on neither the
  // pose nor its covariance. Huber's pull is bounded but not zero (two gross outliers in twelve
  // move the robust solve by ~10 mm); Cauchy's fades (~0.1 mm), at ~1.5 times the iterations.
  bool refitInliers = true;

  // When the result is trusted (PoseSolution::valid).
  double inlierThresholdPx = 3.0;  // an inlier's residual norm at the solution is at most this
  int minInliers = 6;
  double maxRmsPx = 1.0;                  // RMS of the inliers' residual norms
  int maxUnseenPoints = 0;                // matched landmarks the solved pose cannot see
  double minReciprocalCondition = 1e-10;  // of the Jacobi-scaled J^T W J over the inliers
  // Geometry: the largest standard deviation of x, y or z that one pixel of noise would cause,
  // sqrt(diag (J^T W J)^-1). Twelve landmarks on three blocks give ~5 mm; four on one block
  // ~100 mm, which no noise level makes useful.
  double maxPositionSigmaPerPxMm = 30;
  double maxTranslationChangeMm = 300;           // farther than this from the start: diverged
  double maxRotationChangeRad = degToRad(20.0);  // per angle

  // Per-coordinate pixel noise sigma that scales the covariance; 0 estimates it from the
  // inliers' residuals (see PoseSolution::covariance).
  double covarianceSigmaPx = 0;
};

// Why the iterations stopped.
enum class Termination : std::uint8_t {
  kGradient,            // converged: scaled gradient below tolerance (or zero cost)
  kStep,                // converged: the step no longer changes the residuals
  kCost,                // converged: relative cost decrease below tolerance
  kMaxIterations,       // not converged
  kNoProgress,          // the damping grew without bound: no descent step found
  kSingular,            // the damped normal equations could not be solved
  kTooFewObservations,  // fewer seen points than needed for six unknowns (three)
  kInvalidInput,        // too many matches, non-finite input, or a non-positive loss scale
};

constexpr bool converged(Termination t) {
  return t == Termination::kGradient || t == Termination::kStep || t == Termination::kCost;
}

// Why a solution is not to be trusted; the first failing check, in this order.
enum class PoseRejection : std::uint8_t {
  kNone,
  kNotConverged,    // termination is not one of the converged reasons
  kDiverged,        // moved beyond the allowed change from the start, or non-finite
  kTooFewInliers,   // fewer than minInliers
  kPointNotSeen,    // more than maxUnseenPoints landmarks invisible from the solution
  kIllConditioned,  // the inliers' geometry does not fix the pose (rcond, sigma per pixel)
  kRmsTooHigh,      // inlier RMS above maxRmsPx
};

const char* terminationName(Termination t);
const char* poseRejectionName(PoseRejection r);

enum class PointStatus : std::uint8_t {
  kInlier,   // seen, residual norm <= inlierThresholdPx
  kOutlier,  // seen, residual beyond it
  kNotSeen,  // the model cannot project the landmark from the solved pose
};

struct PoseSolution {
  Pose<double> pose;
  // Pose covariance, order x y z rx ry rz (mm^2, mm rad, rad^2): sigma^2 (J^T W J)^-1 with J and
  // the IRLS weights W over the inliers at the solution, and sigma^2 = sum w_i |r_i|^2 / (2n - 6)
  // the weighted per-coordinate residual variance (or covarianceSigmaPx^2 when set). With
  // Gaussian noise well inside the loss scale, W = I and this is the usual Gauss-Newton
  // covariance. Infinite diagonal when it cannot be formed (fewer than 4 inliers, singular).
  Mat<double, 6, 6> covariance;
  double rmsPx = 0;                // sqrt(mean over inliers of |r_i|^2), pixels
  double sigmaPx = 0;              // the sigma that scaled the covariance
  double reciprocalCondition = 0;  // 1-norm rcond of the Jacobi-scaled J^T W J over the inliers
  int inliers = 0;
  int unseen = 0;
  int iterations = 0;  // trial steps over both passes
  Termination termination = Termination::kInvalidInput;
  bool valid = false;
  PoseRejection rejection = PoseRejection::kNotConverged;
  // Per match, in input order; entries past the number of matches are meaningless.
  std::array<PointStatus, kMaxCorrespondences> status{};
  std::array<Vec2<double>, kMaxCorrespondences> residualPx{};  // projected - observed
};

// Solves for the pose of the cone frame in the world (SPEC §1) that best explains the matches.
// The sensor model and options are copied in; solve() allocates nothing and keeps no state, so
// one solver may serve many threads. Its working set (~10 KB) lives on the stack.
class PoseSolver {
 public:
  explicit PoseSolver(const SensorModel<double>& model, const PoseSolverOptions& options = {})
      : model_(model), options_(options) {}

  // At most kMaxCorrespondences matches; `initial` from the refinement stage (SPEC §7).
  PoseSolution solve(std::span<const Correspondence> matches, const Pose<double>& initial) const;

  const SensorModel<double>& model() const { return model_; }
  const PoseSolverOptions& options() const { return options_; }

 private:
  SensorModel<double> model_;
  PoseSolverOptions options_;
};

}  // namespace syclop
