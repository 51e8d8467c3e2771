// What a surveyed map costs a pose, against the survey's own prediction from its covariance
// (SurveyResult::mapCost): a statistical property over many seeds, seconds here and minutes
// under qemu-user, so label "frames" (host only).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "survey_scenario.hpp"

namespace syclop {
namespace {

using test::kPaperModel;
using test::makeScenario;
using test::Scenario;

// Planar RMS error of the used frames' poses against the truth, and its square summed.
double planarSumSq(const SurveyResult& r, const Scenario& s, int* n) {
  double sum = 0;
  for (size_t f = 0; f < s.poses.size(); ++f) {
    if (!r.frameUsed[f]) continue;
    sum += (r.poses[f].t - s.poses[f].t).head<2>().squaredNorm();
    ++*n;
  }
  return sum;
}

// Property, over 64 seeds of 20 frames (and of 40) with 0.05 px of noise: the poses the survey
// gives its frames (landmarks estimated with them) against the poses the same points give with
// every landmark exact (all held fixed: the survey is then each frame's own pose solve). The
// planar RMS error grows by what mapCost predicts from the covariance (measured 31.1 % against
// 30.8 % with 20 frames, 16.5 % against 15.9 % with 40), and twice the frames halve the excess
// variance, as framesForTarget assumes.
TEST(Survey, TheMapsCostToAPoseIsWhatItsCovariancePredicts) {
  constexpr std::uint32_t kSeeds = 64;
  const auto measure = [](int frames, std::uint32_t firstSeed, double* predicted, int* forTarget) {
    double withMap = 0, exact = 0, cost = 0;
    int n = 0, m = 0, runs = 0;
    *forTarget = 0;
    for (std::uint32_t seed = firstSeed; seed < firstSeed + kSeeds; ++seed, ++runs) {
      const Scenario s = makeScenario(seed, frames, 0.05, 0, 30, 40, 1.5);
      const SurveyResult r = LandmarkSurvey(kPaperModel).solve(s.measured, s.fixed, s.frames);
      EXPECT_EQ(r.status, SurveyStatus::kOk) << "seed " << seed;
      withMap += planarSumSq(r, s, &n);
      cost += r.mapCost;
      *forTarget = std::max(*forTarget, r.framesForTarget);
      const std::vector<bool> allFixed(s.truth.size(), true);
      const SurveyResult known = LandmarkSurvey(kPaperModel).solve(s.truth, allFixed, s.frames);
      EXPECT_EQ(known.status, SurveyStatus::kOk) << "seed " << seed;
      EXPECT_NEAR(known.mapCost, 0, 1e-9);  // an exact map costs nothing
      exact += planarSumSq(known, s, &m);
    }
    *predicted = cost / runs;
    return std::sqrt((withMap / n) / (exact / m)) - 1;
  };
  double predicted20 = 0, predicted40 = 0;
  int for20 = 0, for40 = 0;
  const double measured20 = measure(20, 100, &predicted20, &for20);
  const double measured40 = measure(40, 1000, &predicted40, &for40);
  std::printf(
      "20 frames: the map costs %.1f %% (predicted %.1f %%, %d frames for 10 %%); "
      "40 frames: %.1f %% (predicted %.1f %%, %d frames)\n",
      100 * measured20, 100 * predicted20, for20, 100 * measured40, 100 * predicted40, for40);
  // 64 draws of the map's errors: the measured excess variance is known to about a sixth.
  EXPECT_NEAR(measured20, predicted20, 0.05);
  EXPECT_NEAR(measured40, predicted40, 0.03);
  const auto excess = [](double cost) { return (1 + cost) * (1 + cost) - 1; };
  EXPECT_NEAR(excess(predicted40) / excess(predicted20), 0.5, 0.05);
  // Twenty frames of this room leave the map 30 % from an exact one; about 80 bring it to 10 %.
  EXPECT_GT(predicted20, 0.2);
  EXPECT_GT(for20, 60);
  EXPECT_LT(for20, 120);
  EXPECT_NEAR(for40, for20, 0.25 * for20);
}

}  // namespace
}  // namespace syclop
