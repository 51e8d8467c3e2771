// The localizer per frame on the recorded Table 4 frames: end to end (global and tracking) and
// by stage, beside a plain copy of the frame measured in the same run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include "syclop/hal/image_io.hpp"
#include "syclop/hal/localizer_loader.hpp"
#include "syclop/hal/truth_file.hpp"

namespace syclop {
namespace {

struct Data {
  std::unique_ptr<LoadedLocalizer> engine;
  std::vector<Image> frames;
  std::vector<Pose<double>> truth;
};

const Data& data() {
  static const Data d = [] {
    Data x;
    auto e = loadLocalizer(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml",
                           SYCLOP_SOURCE_DIR "/board/maps/paper-lab", "");
    auto t = loadTruth(SYCLOP_SOURCE_DIR "/tests/data/frames/table4");
    if (!e || !t) return x;
    x.engine = std::move(*e);
    for (const TruthPose& p : *t)
      if (auto img = readImage(p.image))
        x.frames.push_back(std::move(*img)), x.truth.push_back(p.pose);
    return x;
  }();
  return d;
}

void BM_CopyFrame(benchmark::State& state) {
  const Image& src = data().frames.at(0);
  Image dst(src.width(), src.height());
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), size_t(src.width()) * src.height());
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
}

// mode 0: global search; 1: tracking from the previous frame's pose.
void BM_Locate(benchmark::State& state) {
  const Data& d = data();
  Localizer& loc = *d.engine->localizer;
  size_t i = 0;
  double extract = 0, search = 0, refine = 0, solve = 0;
  int valid = 0, n = 0;
  Pose<double> prior = d.truth.back();
  std::vector<double> perFrame;
  perFrame.reserve(1 << 20);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const LocalizeResult r = loc.locate(d.frames[i].view(), state.range(0) ? &prior : nullptr);
    perFrame.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    prior = r.pose;
    extract += r.extractUs, search += r.searchUs, refine += r.refineUs, solve += r.solveUs;
    valid += r.valid, ++n;
    i = (i + 1) % d.frames.size();
  }
  state.counters["extract_us"] = extract / n;
  state.counters["search_us"] = search / n;
  state.counters["refine_us"] = refine / n;
  state.counters["solve_us"] = solve / n;
  state.counters["valid"] = double(valid) / n;
  std::sort(perFrame.begin(), perFrame.end());
  state.counters["p50_us"] = perFrame[perFrame.size() / 2];
  state.counters["p99_us"] = perFrame[std::min(perFrame.size() - 1, perFrame.size() * 99 / 100)];
}

void BM_Extract(benchmark::State& state) {
  const Data& d = data();
  LandmarkExtractor ex(SensorModel<double>(d.engine->sensor), ExtractorConfig{});
  std::vector<ImagePoint> pts(kMaxSetPoints);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ex.extract(d.frames[i].view(), pts));
    i = (i + 1) % d.frames.size();
  }
}

BENCHMARK(BM_CopyFrame);
BENCHMARK(BM_Extract)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Locate)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace syclop
