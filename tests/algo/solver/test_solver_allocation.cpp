// The pose solver allocates nothing: this binary links the counting allocation functions
// (tests/support/alloc_counter) and runs 1,000 solves of every kind between two readings of the
// counters.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>
#include <vector>

#include "../model_fixtures.hpp"
#include "alloc_counter.hpp"
#include "syclop/algo/solving/pose_solver.hpp"
#include "trajectory_scene.hpp"

namespace syclop {
namespace {

using Counts = test::AllocCounts;
Counts readCounts() {
  return test::allocationCounts();
}

// The counters see what they should, so that a zero below means something.
TEST(SolverAllocation, CountersWork) {
  // Direct calls of the allocation functions (a new-expression may be elided by the optimiser).
  static void* volatile sink;
  const Counts before = readCounts();
  sink = ::operator new(64);
  ::operator delete(sink);
  sink = std::malloc(64);
  std::free(sink);
  const Counts after = readCounts();
  EXPECT_GE(after.news - before.news, 1);
  if (test::kMallocCounted) {
    EXPECT_GE(after.mallocs - before.mallocs, 2);  // operator new's own malloc, then ours
  }
}

// Property: 1,000 solves allocate nothing, through operator new or malloc: both models, noise,
// outliers and an unseen landmark (both passes), four matches, and a degenerate start.
TEST(SolverAllocation, ThousandSolvesAllocateNothing) {
  const SensorModel<double> model(test::paperSensor());
  const auto landmarks = test::sceneLandmarks();
  // Inputs prepared before counting: the gtest machinery and the inputs may allocate.
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0, 0.1);
  constexpr int kSolves = 1000;
  std::vector<std::array<Correspondence, test::kSceneLandmarks + 1>> inputs(kSolves);
  std::vector<Pose<double>> starts(kSolves);
  for (int i = 0; i < kSolves; ++i) {
    const Pose<double> truth = test::trajectoryPose(i % test::kTrajectoryPositions);
    const PoseTransform<double> tf(truth);
    for (int k = 0; k < test::kSceneLandmarks; ++k) {
      Vec2<double> px;
      projectExact(model, tf, landmarks[k], &px);
      inputs[i][k] = {px + Vec2<double>(noise(rng), noise(rng)), landmarks[k]};
    }
    if (i % 3 == 1) inputs[i][i % 12].pixel.x() += 60;                              // outlier
    inputs[i][12] = {Vec2<double>(400, 300), truth.t + Vec3<double>(300, 0, 800)};  // unseen
    starts[i] = truth;
    starts[i].t += Vec3<double>(8, -6, 2);
    starts[i].r.z() += degToRad(i % 2 ? 0.5 : -0.5);
    if (i % 50 == 7) starts[i].t.x() += 5000;  // hopeless start
  }
  PoseSolverOptions virtualOpt, exactOpt;
  virtualOpt.model = ProjectionModel::kVirtual;
  exactOpt.loss = RobustLoss::kCauchy;
  const PoseSolver solvers[2] = {PoseSolver(model, virtualOpt), PoseSolver(model, exactOpt)};

  int valid = 0;
  const Counts before = readCounts();
  for (int i = 0; i < kSolves; ++i) {
    const PoseSolver& solver = solvers[i % 2];
    const std::span<const Correspondence> all(inputs[i]);
    const std::span<const Correspondence> matches =
        i % 10 == 3 ? all.first(4) : (i % 4 == 0 ? all : all.first(test::kSceneLandmarks));
    valid += solver.solve(matches, starts[i]).valid;
  }
  const Counts after = readCounts();
  std::printf("%d solves (%d valid): %ld operator new, %ld malloc%s\n", kSolves, valid,
              after.news - before.news, after.mallocs - before.mallocs,
              test::kMallocCounted ? "" : " (not counted under a sanitizer)");
  EXPECT_EQ(after.news - before.news, 0);
  EXPECT_EQ(after.mallocs - before.mallocs, 0);
  EXPECT_GT(valid, kSolves / 2);
}

}  // namespace
}  // namespace syclop
