// Forward projection of the virtual-point model per point, with and without its Jacobians,
// in double and float, against the exact model as a reference cost.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

constexpr int kPoints = 1024;

template <typename T>
struct Setup {
  Pose<double> poseD{Vec3<double>(1000, 900, 513), Vec3<double>(0, 0, 1.85)};
  SensorModel<T> model{SensorParams<double>{}.cast<T>()};
  PoseTransform<T> pose{poseD.cast<T>()};
  std::vector<Vec3<T>> points;
  Setup() {
    const SensorModel<double> md(SensorParams<double>{});
    const PoseTransform<double> pd(poseD);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(100, 668), v(20, 556), d(500, 3000);
    while (int(points.size()) < kPoints) {
      Ray<double> ray;
      if (!backProject(md, pd, Vec2<double>(u(rng), v(rng)), &ray)) continue;
      Vec2<double> px;
      const Vec3<double> p = ray.origin + d(rng) * ray.dir;
      if (projectVirtual(md, pd, p, &px) == Visibility::kSeen) points.push_back(p.cast<T>());
    }
  }
};

template <typename T>
void BM_ProjectVirtual(benchmark::State& state) {
  Setup<T> s;
  size_t i = 0;
  for (auto _ : state) {
    Vec2<T> px;
    benchmark::DoNotOptimize(projectVirtual(s.model, s.pose, s.points[i++ % kPoints], &px));
    benchmark::DoNotOptimize(px);
  }
}

template <typename T>
void BM_ProjectVirtualWithPoseJacobian(benchmark::State& state) {
  Setup<T> s;
  size_t i = 0;
  for (auto _ : state) {
    Vec2<T> px;
    Mat<T, 2, 6> j;
    benchmark::DoNotOptimize(
        projectVirtual<T>(s.model, s.pose, s.points[i++ % kPoints], &px, nullptr, &j));
    benchmark::DoNotOptimize(j);
  }
}

template <typename T>
void BM_ProjectVirtualWithAllJacobians(benchmark::State& state) {
  Setup<T> s;
  size_t i = 0;
  for (auto _ : state) {
    Vec2<T> px;
    Mat<T, 2, 3> jp;
    Mat<T, 2, 6> j;
    Mat<T, 2, kSensorParams> js;
    benchmark::DoNotOptimize(
        projectVirtual(s.model, s.pose, s.points[i++ % kPoints], &px, &jp, &j, &js));
    benchmark::DoNotOptimize(js);
  }
}

void BM_ProjectExact(benchmark::State& state) {
  Setup<double> s;
  size_t i = 0;
  for (auto _ : state) {
    Vec2<double> px;
    benchmark::DoNotOptimize(projectExact(s.model, s.pose, s.points[i++ % kPoints], &px));
    benchmark::DoNotOptimize(px);
  }
}

BENCHMARK(BM_ProjectVirtual<double>);
BENCHMARK(BM_ProjectVirtual<float>);
BENCHMARK(BM_ProjectVirtualWithPoseJacobian<double>);
BENCHMARK(BM_ProjectVirtualWithPoseJacobian<float>);
BENCHMARK(BM_ProjectVirtualWithAllJacobians<double>);
BENCHMARK(BM_ProjectVirtualWithAllJacobians<float>);
BENCHMARK(BM_ProjectExact);

}  // namespace
}  // namespace syclop
