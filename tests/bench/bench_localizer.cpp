// The localizer per frame on the recorded Table 4 frames and the office floor's: end to end
// (global and tracking) and
// by stage, p50 and p99, extraction also as a multiple of a plain copy of the frame measured in
// the same run. Run on one core, e.g. `taskset -c 1 bench_localizer`.
#include <benchmark/benchmark.h>

#include <vector>

#include "frame_timing.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/truth_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop {
namespace {

struct Data {
  std::unique_ptr<LoadedLocalizer> engine;
  std::vector<Image> frames;
  std::vector<Pose<double>> truth;
};

Data load(const std::string& map, const std::string& frames) {
  Data x;
  auto e = loadLocalizer(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml", map, "");
  auto t = loadTruth(frames);
  if (!e || !t) return x;
  x.engine = std::move(*e);
  for (const TruthPose& p : *t)
    if (auto img = readImage(p.image))
      x.frames.push_back(std::move(*img)), x.truth.push_back(p.pose);
  return x;
}

// Set 0: paper-lab's Table 4 frames; 1: the office floor's drive; 2: its random poses.
Data& data(int set) {
  static Data paper = load(SYCLOP_SOURCE_DIR "/board/maps/paper-lab",
                           SYCLOP_SOURCE_DIR "/tests/data/frames/table4");
  static Data drive = load(SYCLOP_OFFICE_MAP, SYCLOP_SOURCE_DIR "/tests/data/frames/office/drive");
  static Data random =
      load(SYCLOP_OFFICE_MAP, SYCLOP_SOURCE_DIR "/tests/data/frames/office/random");
  return set == 0 ? paper : set == 1 ? drive : random;
}

// The frames in the order they are located: 0, 1, ..., n - 1, n - 2, ..., 1, 0, 1, ... (back and
// forth along the trajectory, so that tracking always has the previous position's pose).
std::size_t sequenceFrame(std::size_t k, std::size_t n) {
  const std::size_t period = 2 * (n - 1);
  const std::size_t p = k % period;
  return p < n ? p : period - p;
}

// mode 0: global search; 1: tracking from the previous frame's pose; 2: lost, the prior 5 m
// from the frame's truth but with its tilt (a sensor tilted on its mounting, the robot carried
// off: the global search starts from that tilt). Per frame, end to end and
// by stage: p50 and p99 (microseconds), and extraction against a copy of the frame measured in
// the same run. "search" is the base scan ("scan") and the fine search.
void BM_Locate(benchmark::State& state) {
  Data& d = data(int(state.range(1)));
  if (d.frames.empty()) {
    state.SkipWithError("frames or map missing (the office floor is made by the tests/app build)");
    return;
  }
  d.engine->useThreads(int(state.range(2)));
  Localizer& loc = *d.engine->localizer;
  const int mode = int(state.range(0));
  const double copyUs = bench::copyFrameUs(d.frames.at(0));
  bench::Samples total, extract, scan, search, refine, solve;
  int valid = 0;
  int tracked = 0;
  int n = 0;
  double points = 0;
  Pose<double> prior = d.truth.front();
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = sequenceFrame(k++, d.frames.size());
    if (mode == 2) prior = d.truth[i], prior.t.x() += 5000;
    const auto t0 = bench::Clock::now();
    const LocalizeResult r = loc.locate(d.frames[i].view(), mode != 0 ? &prior : nullptr);
    total.add(bench::microsSince(t0));
    extract.add(r.extractUs), solve.add(r.solveUs);
    if (!r.tracked) scan.add(r.scanUs), search.add(r.searchUs), refine.add(r.refineUs);
    if (r.valid && mode == 1) prior = r.pose;
    valid += r.valid, tracked += r.tracked, points += r.extracted, ++n;
  }
  state.counters["valid"] = double(valid) / n;
  state.counters["tracked"] = double(tracked) / n;
  state.counters["points"] = points / n;  // extracted per frame
  total.report(state, "total");
  // The global search's stages, over the frames that ran it (none when every frame tracked).
  if (!scan.empty()) {
    scan.report(state, "scan");
    search.report(state, "search");
    refine.report(state, "refine");
  }
  solve.report(state, "solve");
  bench::reportAgainstCopy(state, extract, copyUs);
  extract.report(state, "extract");
}

// {mode, set, threads}: paper-lab global and tracking; the office drive tracking (with the
// global search where tracking fails) and global, every frame on its own, on one thread and
// with the base scan on two (syclopd's default, loop.search_threads); the office random poses
// global, and lost with their tilt known, on one thread and on two.
BENCHMARK(BM_Locate)
    ->Args({0, 0, 1})
    ->Args({1, 0, 1})
    ->Args({1, 1, 1})
    ->Args({0, 1, 1})
    ->Args({0, 1, 2})
    ->Args({0, 2, 1})
    ->Args({0, 2, 2})
    ->Args({2, 2, 1})
    ->Args({2, 2, 2})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace syclop
