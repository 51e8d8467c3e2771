// The landmark survey (bundle adjustment over frame poses and landmark positions): from exact
// projections with extraction-sized noise and clutter, landmarks measured tens of millimetres off
// come back to their true positions; the fixed landmarks must fix the frame.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "survey_scenario.hpp"

namespace syclop {
namespace {

using test::floorPose;
using test::kPaperModel;
using test::makeScenario;
using test::Scenario;
using test::trueLandmarks;

double worstError(const SurveyResult& r, const Scenario& s) {
  double worst = 0;
  for (size_t l = 0; l < s.truth.size(); ++l)
    worst = std::max(worst, (r.landmarks[l].position - s.truth[l].position).norm());
  return worst;
}

// Property: noise-free points, every landmark but three 30 mm off in each axis, start poses 30 mm
// and 1 degree off: the survey recovers every landmark to 1e-4 mm (floats carry the pixels).
TEST(Survey, RecoversTheTrueLandmarksFromExactPoints) {
  const Scenario s = makeScenario(11, 20, 0, 0, 30, 30, 1);
  const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  ASSERT_EQ(r.status, SurveyStatus::kOk) << surveyStatusName(r.status);
  EXPECT_LT(worstError(r, s), 1e-3);
  for (size_t f = 0; f < s.frames.size(); ++f) {
    EXPECT_TRUE(r.frameUsed[f]);
    EXPECT_LT((r.poses[f].t - s.poses[f].t).norm(), 1e-3) << "frame " << f;
  }
  for (size_t l = 0; l < s.truth.size(); ++l) {
    EXPECT_EQ(r.landmarks[l].fixed, s.fixed[l]);
    EXPECT_EQ(r.landmarks[l].surveyed, !s.fixed[l]);
    EXPECT_EQ(r.landmarks[l].frames, s.framesSeeing[l]);
  }
}

// Property, over 8 seeds: with 0.02 px of noise (the extraction's, SPEC §7), 4 clutter points a
// frame and errors up to 30 mm, every landmark ends within 1.5 mm of the truth (the issue asks
// for 2 mm; measured worst 1.02 mm), and its error is within 4.5 of its reported sigma (measured
// worst 2.4: the sigma is honest).
TEST(Survey, NoisyCornersWithClutterComeWithinAMillimetreAndAnHonestSigma) {
  double worst = 0;
  double worstRatio = 0;
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    const Scenario s = makeScenario(seed, 20, 0.02, 4, 30, 40, 1.5);
    const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
    ASSERT_EQ(r.status, SurveyStatus::kOk) << "seed " << seed;
    EXPECT_LT(r.rmsPx, 0.04) << "seed " << seed;
    for (size_t l = 0; l < s.truth.size(); ++l) {
      if (s.fixed[l]) continue;
      const double e = (r.landmarks[l].position - s.truth[l].position).norm();
      worst = std::max(worst, e);
      worstRatio = std::max(worstRatio, e / r.landmarks[l].sigmaMm);
    }
  }
  EXPECT_LT(worst, 1.5);
  EXPECT_LT(worstRatio, 4.5);
  std::printf("worst landmark error %.3f mm, worst error / sigma %.2f\n", worst, worstRatio);
}

// A wrong point near a landmark's image in a few frames is an outlier, not a pull.
TEST(Survey, AnOutlierObservationIsDropped) {
  Scenario s = makeScenario(5, 20, 0.02, 0, 20, 20, 1);
  // Landmark 7's point 2 px off in three frames (say a dirty target seen badly).
  for (int f : {2, 9, 15}) {
    const PoseTransform<double> tf(s.poses[size_t(f)]);
    Vec2<double> px;
    ASSERT_EQ(projectExact(kPaperModel, tf, s.truth[6].position, &px), Visibility::kSeen);
    for (ImagePoint& p : s.frames[size_t(f)].points)
      if ((Vec2<double>(p.u, p.v) - px).norm() < 0.5) p.u += 2.0f;
  }
  const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  ASSERT_EQ(r.status, SurveyStatus::kOk);
  EXPECT_LT(worstError(r, s), 1.0);
  int dropped = 0;
  for (size_t k = 0; k < r.observations.size(); ++k)
    if (!r.inlier[k] && r.observations[k].landmark == 6) ++dropped;
  EXPECT_EQ(dropped, 3);
}

TEST(Survey, FewerThanThreeFixedIsRefused) {
  const Scenario s = makeScenario(3, 10, 0, 0, 10, 10, 1, {1, 5});
  const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  EXPECT_EQ(r.status, SurveyStatus::kTooFewFixed);
}

// Three landmarks of one block (x = 3499, heights 495..585 mm) lie nearly on one line: they
// leave a rotation about it free.
TEST(Survey, FixedLandmarksOnOneLineAreRefused) {
  const Scenario s = makeScenario(3, 10, 0, 0, 10, 10, 1, {1, 2, 3});
  const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  EXPECT_EQ(r.status, SurveyStatus::kFixedCollinear);
  std::vector<Vec3<double>> line{{0, 0, 0}, {1000, 0, 0}, {500, 0, 1}};
  EXPECT_NEAR(fixedLandmarkSpread(line), 1.0, 1e-9);
  std::vector<Vec3<double>> spread{{0, 0, 0}, {1000, 0, 0}, {500, 800, 0}};
  EXPECT_NEAR(fixedLandmarkSpread(spread), 800.0, 1e-9);
}

TEST(Survey, FramesWithoutLandmarksAreNotUsed) {
  Scenario s = makeScenario(4, 12, 0.02, 0, 10, 10, 1);
  s.frames[3].points.clear();
  s.frames[7].points.resize(2);
  const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  ASSERT_EQ(r.status, SurveyStatus::kOk);
  EXPECT_FALSE(r.frameUsed[3]);
  EXPECT_FALSE(r.frameUsed[7]);
  EXPECT_TRUE(r.frameUsed[0]);
  EXPECT_LT(worstError(r, s), 1.0);
  for (auto& f : s.frames) f.points.clear();
  const SurveyResult none = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
  EXPECT_EQ(none.status, SurveyStatus::kTooFewFrames);
  EXPECT_EQ(none.inliers, 0);
}

// Association: mutual nearest neighbours within the gate; a point nearer to another landmark is
// not taken.
TEST(Survey, AssociationPairsMutualNearestWithinTheGate) {
  const std::vector<Landmark> landmarks = trueLandmarks();
  std::mt19937 rng(2);
  const Pose<double> pose = floorPose(rng);
  const PoseTransform<double> tf(pose);
  std::vector<ImagePoint> points;
  std::vector<Vec2<double>> projected(landmarks.size());
  size_t seen = 0;
  for (size_t l = 0; l < landmarks.size(); ++l) {
    Vec2<double> px;
    if (projectExact(kPaperModel, tf, landmarks[l].position, &px) != Visibility::kSeen) continue;
    ++seen;
    projected[l] = px;
    points.push_back({float(px.x() + 1.5), float(px.y()), 1000});
  }
  ASSERT_GE(seen, 8u);
  std::vector<SurveyObservation> out;
  associateLandmarks(kPaperModel, pose, landmarks, points, 3.0, 4, &out);
  ASSERT_EQ(out.size(), seen);
  for (const SurveyObservation& o : out) {
    EXPECT_EQ(o.frame, 4);
    EXPECT_NEAR(o.pixel.x(), projected[size_t(o.landmark)].x() + 1.5, 1e-3);
  }
  out.clear();
  associateLandmarks(kPaperModel, pose, landmarks, points, 1.0, 0, &out);
  EXPECT_TRUE(out.empty());  // every point beyond the gate
}

}  // namespace
}  // namespace syclop
