// The pose solver allocates nothing: this binary replaces the global allocation functions with
// counting ones and runs 1,000 solves of every kind between two readings of the counters.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>
#include <vector>

#include "../model_fixtures.hpp"
#include "syclop/algo/pose_solver.hpp"
#include "trajectory_scene.hpp"

namespace {

std::atomic<long> gNewCalls{0};
std::atomic<long> gMallocCalls{0};

void* countedNew(std::size_t size) {
  gNewCalls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* countedAlignedNew(std::size_t size, std::align_val_t align) {
  gNewCalls.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}

}  // namespace

// Every replaceable form of operator new and delete ([new.delete]).
void* operator new(std::size_t size) {
  return countedNew(size);
}
void* operator new[](std::size_t size) {
  return countedNew(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return countedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return countedNew(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t align) {
  return countedAlignedNew(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return countedAlignedNew(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

// Eigen's own heap path (aligned_malloc) calls malloc, not operator new, so on glibc the C
// allocator is counted too, forwarding to glibc's internal entry points. Sanitizers bring their
// own allocator, so there only operator new is counted.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define SYCLOP_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  gMallocCalls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  gMallocCalls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  gMallocCalls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  gMallocCalls.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  gMallocCalls.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(align, size);
  return *out != nullptr ? 0 : ENOMEM;
}
void free(void* p) {
  __libc_free(p);
}
}
#else
#define SYCLOP_COUNT_MALLOC 0
#endif

namespace syclop {
namespace {

struct Counts {
  long news, mallocs;
};
Counts readCounts() {
  return {gNewCalls.load(), gMallocCalls.load()};
}

// The counters see what they should, so that a zero below means something.
TEST(SolverAllocation, CountersWork) {
  const Counts before = readCounts();
  auto* v = new std::vector<int>(100);
  delete v;
  void* p = std::malloc(64);
  std::free(p);
  const Counts after = readCounts();
  EXPECT_GE(after.news - before.news, 2);
  if (SYCLOP_COUNT_MALLOC) {
    EXPECT_GE(after.mallocs - before.mallocs, 3);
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
              SYCLOP_COUNT_MALLOC ? "" : " (not counted under a sanitizer)");
  EXPECT_EQ(after.news - before.news, 0);
  EXPECT_EQ(after.mallocs - before.mallocs, 0);
  EXPECT_GT(valid, kSolves / 2);
}

}  // namespace
}  // namespace syclop
