// The pose solver (SPEC §7 "Spatial localization") on the Table 4 trajectory with twelve
// landmarks on three blocks: accuracy of either model, robustness, validity and covariance.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <vector>

#include "../model_fixtures.hpp"
#include "syclop/algo/solving/pose_solver.hpp"
#include "trajectory_scene.hpp"

namespace syclop {
namespace {

using Matches = std::array<Correspondence, test::kSceneLandmarks>;

// Exact projections (SPEC §4) of the scene's landmarks from `pose`, with Gaussian noise of
// `noisePx` per coordinate. Every landmark must be seen: the scene is built for that.
Matches observe(const SensorModel<double>& m, const Pose<double>& pose, double noisePx,
                std::mt19937& rng) {
  const auto landmarks = test::sceneLandmarks();
  const PoseTransform<double> tf(pose);
  std::normal_distribution<double> noise(0, noisePx > 0 ? noisePx : 1);
  Matches out;
  for (int i = 0; i < test::kSceneLandmarks; ++i) {
    Vec2<double> px;
    EXPECT_EQ(projectExact(m, tf, landmarks[i], &px), Visibility::kSeen) << "landmark " << i;
    if (noisePx > 0) px += Vec2<double>(noise(rng), noise(rng));
    out[i] = {px, landmarks[i]};
  }
  return out;
}

Vec3<double> randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Vec3<double>(n(rng), n(rng), n(rng)).normalized();
}

// `pose` moved by `mm` in a random direction and its angles by `deg` along a random direction.
Pose<double> perturb(const Pose<double>& pose, double mm, double deg, std::mt19937& rng) {
  Pose<double> p = pose;
  p.t += mm * randomUnit(rng);
  p.r += degToRad(deg) * randomUnit(rng);
  return p;
}

double angleError(const Pose<double>& a, const Pose<double>& b) {
  return (a.r - b.r).cwiseAbs().maxCoeff();
}

PoseSolverOptions withModel(ProjectionModel model) {
  PoseSolverOptions o;
  o.model = model;
  return o;
}

const SensorModel<double> kPaperModel{test::paperSensor()};

// Property: with the exact model, noise-free exact projections and starts 50 mm and 3 degrees
// off, the solver recovers every trajectory pose to 1e-6 mm and 1e-9 rad, and says it is valid.
TEST(PoseSolver, ExactModelRecoversPoseFromNoiseFreeProjections) {
  const PoseSolver solver(kPaperModel, withModel(ProjectionModel::kExact));
  std::mt19937 rng(1);
  double worstMm = 0;
  double worstRad = 0;
  int maxIterations = 0;
  for (int k = 0; k < test::kTrajectoryPositions; ++k) {
    const Pose<double> truth = test::trajectoryPose(k);
    const Matches matches = observe(kPaperModel, truth, 0, rng);
    for (int trial = 0; trial < 5; ++trial) {
      const PoseSolution s = solver.solve(matches, perturb(truth, 50, 3, rng));
      ASSERT_TRUE(s.valid) << "position " << k << ": " << poseRejectionName(s.rejection) << ", "
                           << terminationName(s.termination);
      EXPECT_EQ(s.inliers, test::kSceneLandmarks);
      EXPECT_LT(s.rmsPx, 1e-6);
      worstMm = std::max(worstMm, (s.pose.t - truth.t).norm());
      worstRad = std::max(worstRad, angleError(s.pose, truth));
      maxIterations = std::max(maxIterations, s.iterations);
    }
  }
  std::printf(
      "exact model, noise-free, 50 mm / 3 deg starts: worst error %.2e mm, %.2e rad, "
      "at most %d iterations\n",
      worstMm, worstRad, maxIterations);
  EXPECT_LT(worstMm, 1e-6);
  EXPECT_LT(worstRad, 1e-9);
}

// Measures the exact model's error with 0.1 px of extraction noise over the trajectory (SPEC §3
// says near 0.5 mm RMS); property: every solve is valid, the planar RMS stays below 1 mm, the
// worst planar error and the rz RMS within about twice what they measure.
TEST(PoseSolver, ExactModelWithTenthPixelNoise) {
  const PoseSolver solver(kPaperModel, withModel(ProjectionModel::kExact));
  std::mt19937 rng(2);
  double sum3 = 0;
  double sum2 = 0;
  double worstPlanar = 0;
  double sumRz = 0;
  double sumRms = 0;
  int n = 0;
  for (int k = 0; k < test::kTrajectoryPositions; ++k) {
    const Pose<double> truth = test::trajectoryPose(k);
    for (int trial = 0; trial < 20; ++trial) {
      const PoseSolution s =
          solver.solve(observe(kPaperModel, truth, 0.1, rng), perturb(truth, 10, 0.5, rng));
      ASSERT_TRUE(s.valid) << poseRejectionName(s.rejection);
      const Vec3<double> e = s.pose.t - truth.t;
      sum3 += e.squaredNorm();
      sum2 += e.head<2>().squaredNorm();
      worstPlanar = std::max(worstPlanar, e.head<2>().norm());
      sumRz += std::pow(radToDeg(s.pose.r.z() - truth.r.z()), 2);
      sumRms += s.rmsPx;
      ++n;
    }
  }
  std::printf(
      "exact model, 0.1 px noise, %d solves: position RMS %.3f mm, planar RMS %.3f mm "
      "(worst %.3f), rz RMS %.4f deg, mean reprojection RMS %.3f px\n",
      n, std::sqrt(sum3 / n), std::sqrt(sum2 / n), worstPlanar, std::sqrt(sumRz / n), sumRms / n);
  EXPECT_LT(std::sqrt(sum2 / n), 1.0);    // measured 0.650 mm
  EXPECT_LT(worstPlanar, 4.3);            // 2x the measured 2.12 mm
  EXPECT_LT(std::sqrt(sumRz / n), 0.03);  // 2x the measured 0.0149 degree
}

// Measures the virtual-point model's error on noise-free exact projections over the trajectory:
// SPEC §3 reports about 2 mm RMS (2.3 mm worst) for the paper's sensor; property: the error is
// of that size (1-4 mm RMS), which is why the final solve uses the exact model.
TEST(PoseSolver, VirtualModelOnExactProjectionsIsMillimetresOff) {
  const PoseSolver solver(kPaperModel, withModel(ProjectionModel::kVirtual));
  std::mt19937 rng(3);
  double sum3 = 0;
  double sum2 = 0;
  double worst = 0;
  double worstRz = 0;
  double worstRms = 0;
  for (int k = 0; k < test::kTrajectoryPositions; ++k) {
    const Pose<double> truth = test::trajectoryPose(k);
    const PoseSolution s =
        solver.solve(observe(kPaperModel, truth, 0, rng), perturb(truth, 10, 0.5, rng));
    ASSERT_TRUE(s.valid) << poseRejectionName(s.rejection);
    const Vec3<double> e = s.pose.t - truth.t;
    sum3 += e.squaredNorm();
    sum2 += e.head<2>().squaredNorm();
    worst = std::max(worst, e.norm());
    worstRz = std::max(worstRz, std::abs(radToDeg(s.pose.r.z() - truth.r.z())));
    worstRms = std::max(worstRms, s.rmsPx);
  }
  const int n = test::kTrajectoryPositions;
  std::printf(
      "virtual model on exact projections: position RMS %.3f mm (worst %.3f), planar RMS "
      "%.3f mm, worst rz %.4f deg, worst reprojection RMS %.3f px\n",
      std::sqrt(sum3 / n), worst, std::sqrt(sum2 / n), worstRz, worstRms);
  EXPECT_GT(std::sqrt(sum3 / n), 1.0);
  EXPECT_LT(std::sqrt(sum3 / n), 4.0);
}

// Property: with the camera centre on the cone axis the virtual-point model is exact (SPEC §3),
// so it too recovers the pose from noise-free exact projections to 1e-6 mm.
TEST(PoseSolver, VirtualModelIsExactForAlignedSensor) {
  const SensorModel<double> aligned(test::alignedSensor());
  const PoseSolver solver(aligned, withModel(ProjectionModel::kVirtual));
  std::mt19937 rng(4);
  for (int k = 0; k < test::kTrajectoryPositions; k += 5) {
    const Pose<double> truth = test::trajectoryPose(k);
    const PoseSolution s =
        solver.solve(observe(aligned, truth, 0, rng), perturb(truth, 50, 3, rng));
    ASSERT_TRUE(s.valid) << poseRejectionName(s.rejection);
    EXPECT_LT((s.pose.t - truth.t).norm(), 1e-6);
  }
}

// Property: with two of the twelve matches grossly wrong (40 px off, or two landmarks' pixels
// swapped as a bad match would), both robust losses converge, flag exactly those two as
// outliers, and after the refit on the inliers recover the noise-free pose to 1e-6 mm. Also
// measures the robust solve alone (no refit), where the outliers still pull: Cauchy's pull must
// stay below 1 mm.
TEST(PoseSolver, RobustLossFlagsGrossOutliers) {
  std::mt19937 rng(5);
  for (const RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (const bool refit : {true, false}) {
      PoseSolverOptions opt = withModel(ProjectionModel::kExact);
      opt.loss = loss;
      opt.refitInliers = refit;
      const PoseSolver solver(kPaperModel, opt);
      double worst = 0;
      for (int k = 0; k < test::kTrajectoryPositions; ++k) {
        const Pose<double> truth = test::trajectoryPose(k);
        Matches matches = observe(kPaperModel, truth, 0, rng);
        const int a = k % test::kSceneLandmarks;
        const int b = (k + 5) % test::kSceneLandmarks;
        if (k % 2 == 0) {
          const double ang = 2 * kPi<double> * k / test::kTrajectoryPositions;
          matches[a].pixel += 40 * Vec2<double>(std::cos(ang), std::sin(ang));
          matches[b].pixel -= 40 * Vec2<double>(std::sin(ang), std::cos(ang));
        } else {
          std::swap(matches[a].pixel, matches[b].pixel);
        }
        const PoseSolution s = solver.solve(matches, perturb(truth, 10, 0.5, rng));
        ASSERT_TRUE(s.valid) << "position " << k << ": " << poseRejectionName(s.rejection);
        EXPECT_EQ(s.inliers, test::kSceneLandmarks - 2);
        for (int i = 0; i < test::kSceneLandmarks; ++i)
          EXPECT_EQ(s.status[i], i == a || i == b ? PointStatus::kOutlier : PointStatus::kInlier)
              << "position " << k << ", match " << i;
        worst = std::max(worst, (s.pose.t - truth.t).norm());
      }
      std::printf("%s loss, %s: worst position error with 2 outliers in 12: %.2e mm\n",
                  loss == RobustLoss::kHuber ? "Huber" : "Cauchy",
                  refit ? "refit on inliers" : "robust solve only", worst);
      if (refit) {
        EXPECT_LT(worst, 1e-6);
      } else if (loss == RobustLoss::kCauchy) {
        EXPECT_LT(worst, 1.0);  // Huber's bounded pull is measured, not bounded, here
      }
    }
  }
}

// Property: four matches over-determine the six parameters but are too few to trust: the solve
// runs, and valid is false for too few inliers. Two matches cannot even be solved.
TEST(PoseSolver, TooFewMatchesAreNotValid) {
  const PoseSolver solver(kPaperModel);
  std::mt19937 rng(6);
  const Pose<double> truth = test::trajectoryPose(8);
  const Matches all = observe(kPaperModel, truth, 0, rng);
  const std::array<Correspondence, 4> four{all[0], all[3], all[5], all[10]};
  const PoseSolution s = solver.solve(four, perturb(truth, 10, 0.5, rng));
  EXPECT_FALSE(s.valid);
  EXPECT_EQ(s.rejection, PoseRejection::kTooFewInliers);
  EXPECT_EQ(s.inliers, 4);

  const PoseSolution two = solver.solve(std::span(all).first(2), truth);
  EXPECT_FALSE(two.valid);
  EXPECT_EQ(two.termination, Termination::kTooFewObservations);
  EXPECT_EQ(two.rejection, PoseRejection::kNotConverged);
}

// Property: a matched landmark the solution cannot see is reported as not seen and, by default,
// makes the result invalid (the match or the pose is wrong); it does not disturb the pose. With
// one unseen landmark allowed, the same solve is valid.
TEST(PoseSolver, UnseenLandmarkIsFlagged) {
  std::mt19937 rng(7);
  const Pose<double> truth = test::trajectoryPose(12);
  const Matches seen = observe(kPaperModel, truth, 0, rng);
  std::array<Correspondence, test::kSceneLandmarks + 1> matches;
  std::copy(seen.begin(), seen.end(), matches.begin());
  // 70 degrees above the horizon: far beyond the mirror's view (SPEC §2).
  matches.back() = {Vec2<double>(400, 300), truth.t + Vec3<double>(300, 0, 800)};
  const Pose<double> start = perturb(truth, 10, 0.5, rng);

  const PoseSolution s = PoseSolver(kPaperModel).solve(matches, start);
  EXPECT_FALSE(s.valid);
  EXPECT_EQ(s.rejection, PoseRejection::kPointNotSeen);
  EXPECT_EQ(s.status.at(test::kSceneLandmarks), PointStatus::kNotSeen);
  EXPECT_EQ(s.unseen, 1);
  EXPECT_EQ(s.inliers, test::kSceneLandmarks);
  EXPECT_LT((s.pose.t - truth.t).norm(), 1e-6);

  PoseSolverOptions tolerant;
  tolerant.maxUnseenPoints = 1;
  EXPECT_TRUE(PoseSolver(kPaperModel, tolerant).solve(matches, start).valid);
}

// Property: landmarks out of the mirror's view at the start (here the start is 100 mm low and
// tilted 5 degrees, which hides two to six of the twelve) are carried as outliers while hidden
// and join in as they come into view: every trajectory pose is recovered to 1e-6 mm with all
// twelve inliers.
TEST(PoseSolver, LandmarksHiddenAtTheStartComeBack) {
  const PoseSolver solver(kPaperModel);
  std::mt19937 rng(13);
  const auto landmarks = test::sceneLandmarks();
  int leastHidden = test::kSceneLandmarks;
  for (int k = 0; k < test::kTrajectoryPositions; ++k) {
    const Pose<double> truth = test::trajectoryPose(k);
    Pose<double> start = truth;
    start.t.z() -= 100;
    start.r.x() += degToRad(5.0);
    const PoseTransform<double> tf(start);
    int hidden = 0;
    for (const Vec3<double>& pw : landmarks) {
      Vec2<double> px;
      hidden += projectExact(kPaperModel, tf, pw, &px) != Visibility::kSeen;
    }
    leastHidden = std::min(leastHidden, hidden);
    const PoseSolution s = solver.solve(observe(kPaperModel, truth, 0, rng), start);
    ASSERT_TRUE(s.valid) << "position " << k << ": " << poseRejectionName(s.rejection);
    EXPECT_EQ(s.inliers, test::kSceneLandmarks);
    EXPECT_LT((s.pose.t - truth.t).norm(), 1e-6);
  }
  EXPECT_GE(leastHidden, 2);
}

// Property: landmarks all on one vertical line leave the pose undetermined (the sensor can
// circle the line, turning to face it), and four on one block leave it nearly so; the solver
// still returns, and says ill-conditioned.
TEST(PoseSolver, DegenerateGeometryIsIllConditioned) {
  const Pose<double> truth = test::trajectoryPose(10);
  const PoseTransform<double> tf(truth);
  std::vector<Correspondence> matches;
  for (double z = 380; z <= 580; z += 25) {
    const Vec3<double> pw(1500, 1900, z);
    Vec2<double> px;
    ASSERT_EQ(projectExact(kPaperModel, tf, pw, &px), Visibility::kSeen);
    matches.push_back({px, pw});
  }
  std::mt19937 rng(8);
  const PoseSolution s = PoseSolver(kPaperModel).solve(matches, perturb(truth, 10, 0.5, rng));
  std::printf("one vertical line of %zu landmarks: %s, %s, reciprocal condition %.1e\n",
              matches.size(), terminationName(s.termination), poseRejectionName(s.rejection),
              s.reciprocalCondition);
  EXPECT_FALSE(s.valid);
  EXPECT_EQ(s.rejection, PoseRejection::kIllConditioned);

  // Four landmarks on one block fix the pose only in theory: with 0.1 px of noise z would be
  // ~10 mm uncertain. Allowed to count as enough inliers, they are still rejected.
  const Matches scene = observe(kPaperModel, truth, 0, rng);
  PoseSolverOptions four;
  four.minInliers = 4;
  const PoseSolution oneBlock =
      PoseSolver(kPaperModel, four).solve(std::span(scene).first(4), perturb(truth, 10, 0.5, rng));
  std::printf("four landmarks on one block: %s, reciprocal condition %.1e\n",
              poseRejectionName(oneBlock.rejection), oneBlock.reciprocalCondition);
  EXPECT_TRUE(converged(oneBlock.termination));
  EXPECT_EQ(oneBlock.rejection, PoseRejection::kIllConditioned);

  // The twelve landmarks of the scene are far from either.
  const PoseSolution good = PoseSolver(kPaperModel).solve(scene, perturb(truth, 10, 0.5, rng));
  std::printf("scene's twelve landmarks: reciprocal condition %.1e\n", good.reciprocalCondition);
  EXPECT_TRUE(good.valid);
  EXPECT_GT(good.reciprocalCondition, 1e-4);
}

// Property: from starts well outside what the refinement delivers (0.05-1 m and up to 90
// degrees off; SPEC §7's refinement leaves ~10 mm) the solver always returns, and whenever it
// says valid the pose is right; a start beyond maxTranslationChangeMm can never be valid.
TEST(PoseSolver, ValidImpliesCorrectFromBadStarts) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> dist(50, 1000), yaw(-kPi<double> / 2, kPi<double> / 2);
  int valid = 0;
  int n = 0;
  for (const ProjectionModel model : {ProjectionModel::kVirtual, ProjectionModel::kExact}) {
    const PoseSolver solver(kPaperModel, withModel(model));
    for (int k = 0; k < test::kTrajectoryPositions; ++k) {
      const Pose<double> truth = test::trajectoryPose(k);
      const Matches matches = observe(kPaperModel, truth, 0.1, rng);
      for (int trial = 0; trial < 10; ++trial) {
        Pose<double> start = truth;
        const double d = dist(rng);
        start.t.head<2>() += d * randomUnit(rng).head<2>().normalized();
        start.r.z() += yaw(rng);
        const PoseSolution s = solver.solve(matches, start);
        ++n;
        if (!s.valid) continue;
        ++valid;
        EXPECT_LT((s.pose.t - truth.t).norm(), 5.0) << "position " << k << ", start " << d;
        EXPECT_LE(d, solver.options().maxTranslationChangeMm + 5);
      }
    }
  }
  std::printf("bad starts: %d of %d solves claimed valid, all of them right\n", valid, n);
  EXPECT_GT(valid, 0);
}

// Property: each validity check fires on its own cause: an iteration limit (not converged), an
// RMS bound below the noise (RMS too high), too many matches and a non-finite pixel (invalid
// input).
TEST(PoseSolver, ValidityChecks) {
  std::mt19937 rng(10);
  const Pose<double> truth = test::trajectoryPose(4);
  const Matches matches = observe(kPaperModel, truth, 0.1, rng);
  const Pose<double> start = perturb(truth, 50, 3, rng);

  PoseSolverOptions opt;
  opt.maxIterations = 1;
  PoseSolution s = PoseSolver(kPaperModel, opt).solve(matches, start);
  EXPECT_EQ(s.termination, Termination::kMaxIterations);
  EXPECT_EQ(s.rejection, PoseRejection::kNotConverged);

  opt = {};
  opt.maxRmsPx = 0.05;
  s = PoseSolver(kPaperModel, opt).solve(matches, start);
  EXPECT_TRUE(converged(s.termination));
  EXPECT_EQ(s.rejection, PoseRejection::kRmsTooHigh);
  EXPECT_GT(s.rmsPx, 0.05);

  std::array<Correspondence, kMaxCorrespondences + 1> tooMany;
  for (size_t i = 0; i < tooMany.size(); ++i) tooMany[i] = matches[i % matches.size()];
  s = PoseSolver(kPaperModel).solve(tooMany, start);
  EXPECT_EQ(s.termination, Termination::kInvalidInput);
  EXPECT_FALSE(s.valid);

  Matches bad = matches;
  bad[3].pixel.x() = std::numeric_limits<double>::quiet_NaN();
  s = PoseSolver(kPaperModel).solve(bad, start);
  EXPECT_EQ(s.termination, Termination::kInvalidInput);
  EXPECT_FALSE(s.valid);
}

// Property: the reported covariance describes the scatter of the solutions over Monte-Carlo
// noise (0.1 px, 2,000 trials at one trajectory pose, exact model): every parameter's empirical
// standard deviation is within 30 % of the predicted one, and with the noise sigma given the
// mean normalized squared error e^T C^-1 e is 6 (the number of parameters) within 10 %.
TEST(PoseSolver, CovarianceMatchesMonteCarloScatter) {
  constexpr int kTrials = 2000;
  constexpr double kNoise = 0.1;
  const Pose<double> truth = test::trajectoryPose(10);
  std::mt19937 rng(11);
  PoseSolverOptions known;
  known.covarianceSigmaPx = kNoise;
  const PoseSolver estimated(kPaperModel), given(kPaperModel, known);
  Mat<double, 6, 6> scatter = Mat<double, 6, 6>::Zero(), predicted = Mat<double, 6, 6>::Zero();
  double nees = 0;
  double sigma = 0;
  for (int i = 0; i < kTrials; ++i) {
    const Matches matches = observe(kPaperModel, truth, kNoise, rng);
    const Pose<double> start = perturb(truth, 10, 0.5, rng);
    const PoseSolution s = estimated.solve(matches, start);
    const PoseSolution g = given.solve(matches, start);
    ASSERT_TRUE(s.valid && g.valid);
    const Mat<double, 6, 1> e = s.pose.toVector() - truth.toVector();
    scatter += e * e.transpose();
    predicted += s.covariance;
    sigma += s.sigmaPx;
    nees += e.dot(g.covariance.ldlt().solve(e));
  }
  scatter /= kTrials;
  predicted /= kTrials;
  nees /= kTrials;
  const char* names[6] = {"x", "y", "z", "rx", "ry", "rz"};
  std::printf(
      "Monte-Carlo scatter vs covariance (%d trials, %.1f px): mean sigma %.3f px, "
      "NEES %.2f\n",
      kTrials, kNoise, sigma / kTrials, nees);
  for (int k = 0; k < 6; ++k) {
    const double emp = std::sqrt(scatter(k, k));
    const double pred = std::sqrt(predicted(k, k));
    const double scale = k < 3 ? 1.0 : radToDeg(1.0);
    std::printf("  %-2s empirical %.4f, predicted %.4f %s, ratio %.3f\n", names[k], emp * scale,
                pred * scale, k < 3 ? "mm " : "deg", emp / pred);
    EXPECT_NEAR(emp / pred, 1.0, 0.3) << names[k];
  }
  EXPECT_NEAR(nees, 6.0, 0.6);
}

}  // namespace
}  // namespace syclop
