// Sensor calibration (paper §3.2, SPEC §6): Levenberg-Marquardt over the 10 calibration
// parameters of SPEC §2 and the box pose of every image, from the calibration points.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "syclop/algo/calibration/pattern_detector.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/algo/sensor/visibility.hpp"
#include "syclop/algo/solving/pose_solver.hpp"

namespace syclop {

// The points of one image and where its box pose starts from: the pose of the cone frame in the
// box frame (X_box = R X_C + t, SPEC §1 with the box as the world), mm and radians.
struct CalibrationImage {
  std::vector<CalibrationPoint> points;
  Pose<double> initialPose;
};

struct CalibratorOptions {
  // The model the residuals use. The virtual-point model (SPEC §3) has analytic sensor
  // Jacobians but is wrong by pixels for a camera centre a few mm off the cone axis; the exact
  // model (SPEC §4) is right (its Jacobians: ExactCalibrationProjector).
  ProjectionModel model = ProjectionModel::kExact;
  // Parameters held at their nominal values (order of SensorParam).
  std::array<bool, kSensorParams> fixed{};
  int maxIterations = 200;  // trial steps per solve
  double initialDamping = 1e-3;
  double gradientTolerance = 1e-10;  // scaled gradient, pixels (see PoseSolverOptions)
  double stepTolerancePx = 1e-9;     // change a step predicts in the residuals
  double costTolerance = 1e-12;      // predicted relative cost decrease
  // Robustness: Huber loss of this scale (pixels) while solving; then the points whose residual
  // norm exceeds max(outlierPx, outlierSigmas * RMS) are dropped and the solve repeated with
  // the squared loss on the rest, until no more are dropped (at most maxOutlierPasses).
  double huberPx = 1.0;
  double outlierPx = 0.5;
  double outlierSigmas = 5;
  int maxOutlierPasses = 4;
};

struct ImageCalibration {
  Pose<double> pose;  // the box pose, as CalibrationImage::initialPose
  Mat<double, 6, 6> poseCovariance = Mat<double, 6, 6>::Zero();
  std::vector<Vec2<double>> residual;  // per point: projected - observed, pixels
  std::vector<bool> inlier;            // per point
  double rmsPx = 0;                    // over its inliers
  int inliers = 0;
};

struct CalibrationResult {
  bool converged = false;
  Termination termination = Termination::kInvalidInput;
  int iterations = 0;
  SensorParams<double> sensor;
  // Covariance of the calibration parameters (order of SensorParam; angles in radians):
  // sigma^2 (J^T J)^-1 over the inliers, sensor block of the full inverse (the box poses
  // marginalised), sigma^2 = sum |r|^2 / (2 n - unknowns).
  Mat<double, kSensorParams, kSensorParams> covariance =
      Mat<double, kSensorParams, kSensorParams>::Zero();
  Mat<double, kSensorParams, 1> sigma = Mat<double, kSensorParams, 1>::Zero();
  std::vector<ImageCalibration> images;
  double rmsPx = 0;  // over all inliers: sqrt(mean |r|^2)
  double sigmaPx = 0;
  int points = 0;
  int inliers = 0;
  // Observability: reciprocal condition number (smallest over largest eigenvalue) of the
  // column-scaled J^T J of all unknowns, and the unit eigenvector of its smallest eigenvalue
  // over (sensor parameters, then 6 per image) in that scaling.
  double reciprocalCondition = 0;
  std::vector<double> weakestDirection;
};

// The exact projection of cone-frame points (SPEC §4) at one sensor, with the Jacobians the
// calibration needs. d(pixel)/d(P_C) is analytic (implicit differentiation of the mirror-point
// equation, projectExactCone). Of d(pixel)/d(calibration parameters), the intrinsic columns
// (au av u0 v0 k1) are analytic: the mirror point depends only on where the camera centre is,
// so the intrinsics act through the pinhole alone, whose Jacobian is taken at the mirror point.
// The extrinsic ones (crx cry ctx cty ctz) move the centre and the mirror point with it through
// the 1-D reflection equation; they are central differences of the exact projection (10 more
// projections per point, which this offline tool can afford).
class ExactCalibrationProjector {
 public:
  explicit ExactCalibrationProjector(const SensorParams<double>& sensor);

  // As projectExactCone; the Jacobians are written only when the result is Visibility::kSeen
  // (a difference column stays 0 where a perturbed sensor does not see the point).
  Visibility project(const Vec3<double>& pc, Vec2<double>* px, Mat<double, 2, 3>* jCone = nullptr,
                     Mat<double, 2, kSensorParams>* jSensor = nullptr) const;

  const SensorModel<double>& model() const { return model_; }

  // Central-difference steps of the extrinsic parameters (crx cry in radians, ctx cty ctz in mm):
  // small enough that the second-order error is far below the pixel, large enough that the exact
  // projection's ~1e-12 px round-off does not matter.
  static constexpr std::array<double, kSensorParams - kCrx> kSteps = {1e-5, 1e-5, 1e-3, 1e-3, 1e-3};

 private:
  SensorModel<double> model_;
  std::vector<SensorModel<double>> plus_, minus_;  // per extrinsic parameter, stepped
};

// Solves for the sensor (and the box poses) that best explain the calibration points, with the
// model's analytic Jacobians (for the exact model, ExactCalibrationProjector's).
//
// Gauge: the camera's rotation about the cone axis is not a parameter (fixed to 0, SPEC §1), so
// the cone frame's azimuth is defined by the camera and every image's box yaw is observable;
// the mirror's known shape (R, H) and the box's known size fix the scale and the box's height
// on the axis. No other parameter needs fixing; `reciprocalCondition` shows it per solve.
class Calibrator {
 public:
  Calibrator(const SensorParams<double>& nominal, const CalibratorOptions& options = {})
      : nominal_(nominal), options_(options) {}

  // One solve over all images: shared sensor, one box pose per image.
  CalibrationResult solve(std::span<const CalibrationImage> images) const;

  const CalibratorOptions& options() const { return options_; }

 private:
  SensorParams<double> nominal_;
  CalibratorOptions options_;
};

// The paper's protocol (Table 2) next to the joint solve: every image calibrated alone, the
// mean and spread of each parameter over them, and the joint solution over all images.
struct CalibrationStudy {
  std::vector<CalibrationResult> perImage;  // converged or not, in input order
  Mat<double, kSensorParams, 1> mean = Mat<double, kSensorParams, 1>::Zero();
  Mat<double, kSensorParams, 1> spread = Mat<double, kSensorParams, 1>::Zero();  // sample SD
  int averaged = 0;                                                              // converged
  CalibrationResult joint;
};

CalibrationStudy calibrateStudy(const Calibrator& calibrator,
                                std::span<const CalibrationImage> images);

}  // namespace syclop
