// Landmark extraction per frame against a plain copy of the frame (the floor of any one-pass
// method), on a synthetic 768 x 576 frame with 12 X-corners and clutter inside the mirror disc.
// Run on one core, e.g. `taskset -c 1 bench_extraction`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "frame_timing.hpp"
#include "syclop/algo/extraction/landmark_extractor.hpp"

namespace syclop {
namespace {

Image syntheticFrame() {
  Image img(768, 576, 0);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 2);
  for (int j = 0; j < 576; ++j)
    for (int i = 0; i < 768; ++i) {
      const double x = i - 392.8;
      const double y = j - 283.6;
      const double r = std::hypot(x, y);
      const double az = std::atan2(y, x);
      if (r > 265) continue;  // housing
      // Checker targets every 30 degrees at radius 150, clutter bars and discs elsewhere.
      const double a = std::fmod(az + 8 * kPi<double>, kPi<double> / 6) - kPi<double> / 12;
      const double t = a * r;
      const double rr = r - 150;
      float v = 230;
      if (std::abs(t) < 8 && std::abs(rr) < 30) v = (t > 0) == (rr > 0) ? 25 : 230;
      if (std::abs(t) > 14 && std::hypot(std::abs(t) - 22, std::fmod(r, 40) - 20) < 6) v = 25;
      img.at(i, j) = std::uint8_t(std::clamp(v + noise(rng), 0.0f, 255.0f));
    }
  return img;
}

// Per frame: p50 and p99 (microseconds) and as multiples of a copy of the frame measured in the
// same run.
void BM_ExtractLandmarks(benchmark::State& state) {
  const Image src = syntheticFrame();
  LandmarkExtractor ex(SensorModel<double>(SensorParams<double>{}), ExtractorConfig{});
  std::vector<ImagePoint> pts(64);
  const double copyUs = bench::copyFrameUs(src);
  bench::Samples perFrame;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = bench::Clock::now();
    n = ex.extract(src.view(), pts);
    benchmark::DoNotOptimize(pts.data());
    perFrame.add(bench::microsSince(t0));
  }
  state.counters["points"] = n;
  state.counters["candidates"] = ex.lastCandidates();
  float weakest = 1e9f;
  for (int k = 0; k < n; ++k) weakest = std::min(weakest, pts[k].strength);
  state.counters["weakest"] = weakest;
  perFrame.report(state, "extract");
  bench::reportAgainstCopy(state, perFrame, copyUs);
}

BENCHMARK(BM_ExtractLandmarks)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace syclop
