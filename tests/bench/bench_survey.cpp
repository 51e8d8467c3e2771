// The landmark survey's bundle adjustment on the tape-room (16 landmarks, 13 of them 30 mm off,
// 20 frames about the room, exact projections with 0.02 px of noise and 4 clutter points a
// frame), against one pose solve of 16 matches measured in the same run as the baseline.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "syclop/algo/calibration/survey.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

struct Scenario {
  std::vector<Landmark> measured;
  std::vector<bool> fixed;
  std::vector<SurveyFrame> frames;
  std::vector<Correspondence> firstMatches;  // frame 0's, for the baseline
  Pose<double> firstPose;
};

const SensorModel<double>& model() {
  static const SensorModel<double> m{SensorParams<double>{}};
  return m;
}

Scenario makeScenario() {
  auto truth = loadMapLandmarks(SYCLOP_SOURCE_DIR "/board/maps/tape-room");
  if (!truth) std::abort();
  Scenario s;
  s.measured = *truth;
  s.fixed.assign(truth->size(), false);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> error(-30, 30);
  std::normal_distribution<double> noise(0, 0.02);
  std::uniform_real_distribution<double> u(150, 620), v(60, 520);
  for (size_t l = 0; l < truth->size(); ++l) {
    const int id = (*truth)[l].id;
    s.fixed[l] = id == 1 || id == 7 || id == 12;
    if (!s.fixed[l]) s.measured[l].position += Vec3<double>(error(rng), error(rng), error(rng));
  }
  for (int k = 0; k < 20; ++k) {
    const double a = 2 * kPi<double> * k / 20;
    Pose<double> p;
    p.t << 2000 + 1150 * std::cos(a), 1500 + 750 * std::sin(a), 511.5;
    p.r << 0, 0, a + kPi<double> / 2;
    SurveyFrame f;
    const PoseTransform<double> tf(p);
    for (const Landmark& l : *truth) {
      Vec2<double> px;
      if (projectExact(model(), tf, l.position, &px) != Visibility::kSeen) continue;
      px += Vec2<double>(noise(rng), noise(rng));
      f.points.push_back({float(px.x()), float(px.y()), 1000});
      if (k == 0) s.firstMatches.push_back({px, l.position});
    }
    for (int c = 0; c < 4; ++c) f.points.push_back({float(u(rng)), float(v(rng)), 500});
    f.initialPose = p;
    f.initialPose.t += Vec3<double>(15, -10, 0);
    if (k == 0) s.firstPose = f.initialPose;
    s.frames.push_back(f);
  }
  return s;
}

void BM_SurveyTapeRoom20Frames(benchmark::State& state) {
  const Scenario s = makeScenario();
  const LandmarkSurvey survey(model());
  for (auto _ : state) {
    const SurveyResult r = survey.solve(s.measured, s.fixed, s.frames);
    benchmark::DoNotOptimize(r.rmsPx);
    if (r.status != SurveyStatus::kOk) state.SkipWithError("survey failed");
  }
}
BENCHMARK(BM_SurveyTapeRoom20Frames)->Unit(benchmark::kMillisecond);

// The baseline: one exact pose solve of frame 0's 16 matches.
void BM_PoseSolve16(benchmark::State& state) {
  const Scenario s = makeScenario();
  const PoseSolver solver(model());
  for (auto _ : state) {
    const PoseSolution p = solver.solve(s.firstMatches, s.firstPose);
    benchmark::DoNotOptimize(p.rmsPx);
  }
}
BENCHMARK(BM_PoseSolve16)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace syclop
