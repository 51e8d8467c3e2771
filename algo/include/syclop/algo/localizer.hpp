// The localization method end to end (SPEC §7): X-corner extraction, image-base scan with the
// partial Hausdorff distance, a fine search and the paper's refinement, then the robust LM solve
// with the exact model. No heap allocation per frame.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "syclop/algo/hausdorff.hpp"
#include "syclop/algo/image.hpp"
#include "syclop/algo/image_base.hpp"
#include "syclop/algo/landmark_extractor.hpp"
#include "syclop/algo/pose_solver.hpp"

namespace syclop {

// The solver's defaults, but a trusted pose needs 8 inliers: with 6 (exactly determined) or 7 a
// wrong match among clutter can fit as well as a right one.
inline PoseSolverOptions localizerSolverOptions() {
  PoseSolverOptions o;
  o.minInliers = 8;
  return o;
}

inline constexpr int kMaxWindows = 16;

struct LocalizerConfig {
  ExtractorConfig extractor;
  PoseSolverOptions solver = localizerSolverOptions();
  int minPoints = 6;          // extracted points needed to try at all
  int modelRank = 8;          // K of the partial distance base -> image (landmarks)
  int imageRank = 8;          // K of image -> base (extracted points, clutter included)
  int windows = 6;            // best base positions searched finely (<= kMaxWindows)
  int verify = 6;             // best fine-search hypotheses refined and solved, at most
  double fineStepMm = 100;    // fine search grid, about each window's centre
  double fineHalfMm = 300;    // half width: the window plus a margin into its neighbours
  double fineYawHalfDeg = 6;  // about the base entry's orientation
  double fineYawStepDeg = 1;
  // Correspondences further apart than this are not used: a wide gate from the start pose
  // (refined, or the tracking prior), a tight one from the first solution.
  double startGatePx = 20;
  double matchGatePx = 3;
  // Hypotheses scoring beyond this factor of the best are not tried once a pose is trusted.
  double ambiguityRatio = 1.5;
  double ambiguityMm = 100;     // two trusted poses further apart than this are ambiguous
  double trackMaxStepMm = 150;  // tracking accepts a pose this close to the prior
};

enum class LocalizeStatus : std::uint8_t {
  kOk,
  kBadFrame,      // wrong size
  kTooFewPoints,  // extraction found fewer than minPoints, or too few matched
  kNoMatch,       // no base entry scores within bounds
  kAmbiguous,     // two distant poses explain the points equally well
  kDiverged,      // the solve did not converge or ran away
  kHighRms,       // converged but the residuals are too large
  kIllPosed,      // the matched landmarks do not fix the pose
};
const char* localizeStatusName(LocalizeStatus s);

struct LocalizeResult {
  bool valid = false;
  LocalizeStatus status = LocalizeStatus::kNoMatch;
  Pose<double> pose;  // mm, radians; cone frame in the world
  Mat<double, 6, 6> covariance = Mat<double, 6, 6>::Zero();
  double rmsPx = 0;
  int inliers = 0;
  int extracted = 0;
  bool tracked = false;  // solved from the prior without the global search
  // Microseconds per stage: extraction, base scan + fine search, refinement, LM solve.
  double extractUs = 0, searchUs = 0, refineUs = 0, solveUs = 0;
};

class Localizer {
 public:
  // All buffers are sized here; `base` must outlive the localizer. At most kEntryPoints
  // landmarks, in the base's slot order.
  Localizer(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
            const ImageBaseView& base, const LocalizerConfig& config);

  // Localizes one 8-bit frame. `prior` (tracking): a recent trusted pose to start from; when
  // that fails the global search runs.
  LocalizeResult locate(const ImageView& frame, const Pose<double>* prior = nullptr);

  // The same from points already extracted (pixels, image frame): for tests and for other
  // extractors.
  LocalizeResult locatePoints(std::span<const ImagePoint> points,
                              const Pose<double>* prior = nullptr);

  // The points extracted from the last frame.
  std::span<const ImagePoint> lastPoints() const { return {points_.data(), size_t(nPoints_)}; }

 private:
  struct Hypothesis {
    double x = 0, y = 0, rz = 0;
    std::int32_t scoreSq = kNoMatchSq;
  };
  LocalizeResult locateFromPoints(LocalizeResult r, const Pose<double>* prior);
  // Projects the landmarks from (x, y, base height, 0, 0, rz) into `out` (slot = landmark).
  void projectModel(double x, double y, double rz, std::array<Point16, kEntryPoints>* out) const;
  std::int32_t score(const std::array<Point16, kEntryPoints>& model, std::int32_t bound) const;
  Hypothesis fineSearch(double xc, double yc, double rzc) const;
  Hypothesis refine(const Hypothesis& start) const;
  // Matches at `pose`, solves; fills result. Returns true when the solution is valid.
  bool solveFrom(const Pose<double>& pose, LocalizeResult* result) const;

  SensorModel<double> sensor_;
  std::array<Landmark, kEntryPoints> landmarks_{};
  int nLandmarks_ = 0;
  ImageBaseView base_;
  LocalizerConfig config_;
  LandmarkExtractor extractor_;
  PoseSolver solver_;
  const HausdorffKernel* kernel_;
  Vec2<double> apexPx_;
  double imageTurn_ = 1;  // image rotation per unit rz about the apex image (+1 or -1)
  std::array<ImagePoint, kMaxSetPoints> points_{};
  int nPoints_ = 0;
  ImagePoints image_;
};

}  // namespace syclop
