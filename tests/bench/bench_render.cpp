// The simulator's cost: a 768 x 576 frame of paper-lab at 4 x 4 supersampling on one thread
// (issue 3 asks for under 1 s), its parts, and the BVH build.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

// The benchmark folder's CMake gives no source path; this file's own path (absolute in CMake
// builds) leads to the committed map.
std::string sourceDir() {
  const std::string file = __FILE__;
  return file.substr(0, file.rfind("tests/bench/"));
}

const Map& paperLab() {
  static const Map map = [] {
    auto m = loadMap(sourceDir() + "board/maps/paper-lab");
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      std::abort();
    }
    return std::move(*m);
  }();
  return map;
}

// Table 4, position 11.
const Pose<double> kPose{Vec3<double>(1430.26, 1052.05, 511.55),
                         Vec3<double>(0, 0, degToRad(106.0))};

void BM_RenderFrame(benchmark::State& state) {
  const Bvh bvh(paperLab().scene);
  const Renderer renderer(SensorParams<double>{}, bvh);
  RenderOptions o;
  o.supersample = int(state.range(0));
  o.blurSigma = 0.7;
  o.noiseSigma = 2;
  o.threads = int(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(kPose, o));
  state.counters["samples/s"] =
      benchmark::Counter(double(state.iterations()) * 768 * 576 * o.supersample * o.supersample,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)
    ->Args({4, 1})
    ->Args({1, 1})
    ->Args({4, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_RenderVirtualPoint(benchmark::State& state) {
  const Bvh bvh(paperLab().scene);
  const Renderer renderer(SensorParams<double>{}, bvh);
  RenderOptions o;
  o.supersample = 4;
  o.model = ReflectionModel::kVirtualPoint;
  for (auto _ : state) benchmark::DoNotOptimize(renderer.trace(kPose, o));
}
BENCHMARK(BM_RenderVirtualPoint)->Unit(benchmark::kMillisecond);

// Blur, noise and quantisation of a traced frame.
void BM_FinishFrame(benchmark::State& state) {
  const Bvh bvh(paperLab().scene);
  const Renderer renderer(SensorParams<double>{}, bvh);
  RenderOptions o;
  o.supersample = 1;
  o.blurSigma = 0.7;
  o.noiseSigma = 2;
  const GreyImage grey = renderer.trace(kPose, o);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.finish(grey, o));
}
BENCHMARK(BM_FinishFrame)->Unit(benchmark::kMillisecond);

void BM_BuildBvh(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(Bvh(paperLab().scene));
  state.counters["triangles"] = double(paperLab().scene.triangles.size());
}
BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace syclop
