// Landmark survey: the landmark positions of a map refined from frames taken at unknown poses, by
// a bundle adjustment over every frame pose and every landmark not held fixed, with the exact
// model (SPEC §4). The few landmarks measured exactly (at least three, not collinear) fix the
// world frame; the others may start tens of millimetres off (a tape measure's error).
#pragma once

#include <span>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/extraction/landmark_extractor.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/algo/solving/pose_solver.hpp"

namespace syclop {

// One landmark seen in one frame.
struct SurveyObservation {
  int frame = 0;                              // index into the frames
  int landmark = 0;                           // index into the landmarks
  Vec2<double> pixel = Vec2<double>::Zero();  // extracted, pixels, image frame
};

// A frame: its X-corners and where its pose starts from (the localizer's, possibly rough).
struct SurveyFrame {
  std::vector<ImagePoint> points;
  Pose<double> initialPose;
};

struct SurveyOptions {
  // Association: at each gate in turn (pixels, widest first) every landmark is paired with the
  // nearest extracted point within it, when that point has no nearer landmark; the adjustment
  // then runs and the next, narrower gate associates again from its result.
  std::vector<double> gatesPx = {40, 20, 8, 3};
  int minFrameObservations = 5;   // a frame seeing fewer landmarks is left out
  int minLandmarkFrames = 2;      // a free landmark seen in fewer frames is not surveyed
  double minFixedSpreadMm = 200;  // each fixed landmark this far at least from the line of two
  int maxIterations = 200;        // trial steps per adjustment
  double initialDamping = 1e-3;
  double gradientTolerance = 1e-10;  // see LmSettings
  double stepTolerancePx = 1e-9;
  double costTolerance = 1e-12;
  // Robustness, as in the calibrator: Huber loss while associating; then observations beyond
  // max(outlierPx, outlierSigmas x the RMS of the better 80 %) are dropped and the squared loss
  // solves the rest, until the inlier set settles (at most maxOutlierPasses).
  double huberPx = 1.0;
  double outlierPx = 0.5;
  double outlierSigmas = 5;
  int maxOutlierPasses = 4;
  // The map's cost to a pose (SurveyResult::mapCost) that framesForTarget is for.
  double mapCostTarget = 0.10;
};

enum class SurveyStatus : std::uint8_t {
  kOk,
  kTooFewFixed,     // fewer than three fixed landmarks
  kFixedCollinear,  // the fixed landmarks are (nearly) on one line: the frame is not fixed
  kFixedNotSeen,    // fewer than three fixed landmarks are seen in the used frames
  kTooFewFrames,    // no frame sees enough landmarks
  kNotConverged,    // the adjustment did not converge
};
const char* surveyStatusName(SurveyStatus s);

struct SurveyedLandmark {
  Vec3<double> position = Vec3<double>::Zero();    // mm, world frame
  Vec3<double> correction = Vec3<double>::Zero();  // position - the map's
  // Covariance of the position (mm^2), from sigma^2 (J^T J)^-1 over the inliers; zero when held
  // fixed, infinite diagonal when not surveyed.
  Mat3<double> covariance = Mat3<double>::Zero();
  double sigmaMm = 0;  // sqrt of the largest diagonal entry
  int frames = 0;      // frames with an inlier observation of it
  double rmsPx = 0;    // of its inlier residuals
  bool fixed = false;
  bool surveyed = false;  // its position was adjusted (free and seen often enough)
};

struct SurveyResult {
  SurveyStatus status = SurveyStatus::kTooFewFrames;
  Termination termination = Termination::kInvalidInput;
  int iterations = 0;
  std::vector<SurveyedLandmark> landmarks;      // in the map's order
  std::vector<Pose<double>> poses;              // per frame (the initial pose when not used)
  std::vector<bool> frameUsed;                  // per frame
  std::vector<SurveyObservation> observations;  // the last association
  std::vector<Vec2<double>> residualPx;         // per observation: projected - observed
  std::vector<bool> inlier;                     // per observation
  double rmsPx = 0;                             // over the inliers
  double sigmaPx = 0;  // per-coordinate residual sigma that scales the covariances
  int inliers = 0;
  // What the surveyed landmarks' own uncertainty costs a pose, at the survey's frames: how much
  // larger the planar standard deviation of their poses is with the landmarks estimated than it
  // would be with every landmark exact, from the covariance (0.2: 20 %). Any estimator from the
  // same frames pays about that much (the Cramer-Rao bound); its excess variance
  // ((1 + mapCost)^2 - 1) falls as 1 / frames.
  double mapCost = 0;
  // About how many frames like these bring mapCost to SurveyOptions::mapCostTarget.
  int framesForTarget = 0;
};

// The landmarks seen from `pose`, each paired with the nearest of `points` within gatePx when no
// other landmark is nearer to that point (mutual nearest neighbours). Appends to *out with
// `frame` as the frame index.
void associateLandmarks(const SensorModel<double>& sensor, const Pose<double>& pose,
                        std::span<const Landmark> landmarks, std::span<const ImagePoint> points,
                        double gatePx, int frame, std::vector<SurveyObservation>* out);

// How far the fixed landmarks are from lying on one line (mm): the distance from the line through
// the two farthest apart of the one farthest from it. They fix the world frame only when this is
// well above zero (SurveyOptions::minFixedSpreadMm).
double fixedLandmarkSpread(std::span<const Vec3<double>> fixed);

class LandmarkSurvey {
 public:
  LandmarkSurvey(const SensorModel<double>& sensor, const SurveyOptions& options = {})
      : sensor_(sensor), options_(options) {}

  // `fixed[i]`: landmark i is exact and held. Landmarks start at the map's positions.
  SurveyResult solve(std::span<const Landmark> landmarks, const std::vector<bool>& fixed,
                     std::span<const SurveyFrame> frames) const;

 private:
  SensorModel<double> sensor_;
  SurveyOptions options_;
};

}  // namespace syclop
