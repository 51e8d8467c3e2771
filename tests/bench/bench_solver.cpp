// The pose solver per solve, twelve landmarks from the refinement's typical start (about 10 mm
// and 0.5 degrees off, SPEC §7), with either model; and one exact projection with its Jacobian.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "../algo/solver/trajectory_scene.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"
#include "syclop/algo/solving/pose_solver.hpp"

namespace syclop {
namespace {

constexpr int kProblems = 64;

struct Problem {
  std::array<Correspondence, test::kSceneLandmarks> matches;
  Pose<double> start;
};

// Exact projections of the scene from the trajectory with 0.1 px of noise; starts 10 mm off in a
// random horizontal direction, 0.5 degrees off in rz, at the nominal height, level.
std::vector<Problem> makeProblems() {
  const SensorModel<double> model(SensorParams<double>{});
  const auto landmarks = test::sceneLandmarks();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  std::uniform_real_distribution<double> dir(0, 2 * kPi<double>);
  std::vector<Problem> out(kProblems);
  for (int i = 0; i < kProblems; ++i) {
    Pose<double> truth = test::trajectoryPose(i % test::kTrajectoryPositions);
    truth.r.x() = degToRad(0.1 * ((i % 3) - 1));
    truth.r.y() = degToRad(-0.1 * ((i % 5) - 2));
    const PoseTransform<double> tf(truth);
    for (int k = 0; k < test::kSceneLandmarks; ++k) {
      Vec2<double> px;
      projectExact(model, tf, landmarks[k], &px);
      out[i].matches[k] = {px + Vec2<double>(noise(rng), noise(rng)), landmarks[k]};
    }
    const double a = dir(rng);
    out[i].start = truth;
    out[i].start.t += Vec3<double>(10 * std::cos(a), 10 * std::sin(a), 0);
    out[i].start.t.z() = 512;
    out[i].start.r << 0, 0, truth.r.z() + degToRad(i % 2 ? 0.5 : -0.5);
  }
  return out;
}

// With `outliers`, two of the twelve pixels are moved 40 px: the robust pass, then the refit.
void solveBench(benchmark::State& state, ProjectionModel model, bool outliers = false) {
  std::vector<Problem> problems = makeProblems();
  if (outliers)
    for (int i = 0; i < kProblems; ++i) {
      problems[i].matches[i % test::kSceneLandmarks].pixel.x() += 40;
      problems[i].matches[(i + 5) % test::kSceneLandmarks].pixel.y() -= 40;
    }
  PoseSolverOptions opt;
  opt.model = model;
  const PoseSolver solver(SensorModel<double>(SensorParams<double>{}), opt);
  size_t i = 0;
  int valid = 0;
  int iterations = 0;
  int solves = 0;
  for (auto _ : state) {
    const Problem& p = problems[i++ % kProblems];
    const PoseSolution s = solver.solve(p.matches, p.start);
    benchmark::DoNotOptimize(s.pose);
    valid += s.valid, iterations += s.iterations, ++solves;
  }
  state.counters["valid"] = double(valid) / solves;
  state.counters["iterations"] = double(iterations) / solves;
}

void BM_SolveVirtual(benchmark::State& state) {
  solveBench(state, ProjectionModel::kVirtual);
}
void BM_SolveExact(benchmark::State& state) {
  solveBench(state, ProjectionModel::kExact);
}
void BM_SolveExactTwoOutliers(benchmark::State& state) {
  solveBench(state, ProjectionModel::kExact, true);
}

template <bool kWithJacobian>
void projectExactBench(benchmark::State& state) {
  const SensorModel<double> model(SensorParams<double>{});
  const PoseTransform<double> pose(test::trajectoryPose(10));
  const auto landmarks = test::sceneLandmarks();
  size_t i = 0;
  for (auto _ : state) {
    Vec2<double> px;
    Mat<double, 2, 6> j;
    const Vec3<double>& pw = landmarks[i++ % test::kSceneLandmarks];
    if constexpr (kWithJacobian)
      benchmark::DoNotOptimize(projectExact<double>(model, pose, pw, &px, nullptr, &j));
    else
      benchmark::DoNotOptimize(projectExact(model, pose, pw, &px));
    benchmark::DoNotOptimize(px);
    benchmark::DoNotOptimize(j);
  }
}
void BM_ProjectExact(benchmark::State& state) {
  projectExactBench<false>(state);
}
void BM_ProjectExactWithPoseJacobian(benchmark::State& state) {
  projectExactBench<true>(state);
}

BENCHMARK(BM_SolveVirtual)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolveExact)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolveExactTwoOutliers)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ProjectExact);
BENCHMARK(BM_ProjectExactWithPoseJacobian);

}  // namespace
}  // namespace syclop
