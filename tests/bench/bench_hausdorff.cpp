// Hausdorff matching speed per instruction set: a full image-base scan (entries per second) and
// single pairs, on a base projected with the virtual-point model from a SPEC §7-like scene.
#include <benchmark/benchmark.h>

#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "syclop/algo/matching/hausdorff.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

// Twelve landmarks, four on each of three block faces, 0.44-0.58 m high (mm, world frame).
const Vec3<double> kLandmarks[12] = {
    {400, 1800, 450}, {800, 1800, 450},  {400, 1800, 570}, {800, 1800, 570},
    {3300, 500, 460}, {3300, 1100, 460}, {3300, 500, 560}, {3300, 1100, 560},
    {1600, 150, 440}, {2300, 150, 440},  {1600, 150, 580}, {2300, 150, 580},
};

BaseEntry16 project(const SensorModel<double>& model, const Pose<double>& pose) {
  const PoseTransform<double> transform(pose);
  BaseEntry16 entry;
  for (int i = 0; i < 12; ++i) {
    Vec2<double> px;
    if (projectVirtual(model, transform, kLandmarks[i], &px) == Visibility::kSeen) {
      quantizePoint(px.x(), px.y(), &entry.p[size_t(i)]);
    }
  }
  return entry;
}

// The base (7 x 5 positions 500 x 400 mm apart, 720 orientations: 25 200 entries) and one frame:
// the landmarks seen from a pose between grid nodes, 0.3 px noise, one missed, 26 clutter
// points on the mirror's image ring.
struct Scene {
  std::vector<BaseEntry16> base;
  ImagePoints frame;
  BaseEntry16 truth;
  int seenAtLeast9 = 0;

  Scene() {
    const SensorModel<double> model{SensorParams<double>{}};
    for (int ix = 0; ix < 7; ++ix) {
      for (int iy = 0; iy < 5; ++iy) {
        for (int o = 0; o < 720; ++o) {
          const Pose<double> pose{Vec3<double>(250 + 500 * ix, 200 + 400 * iy, 513),
                                  Vec3<double>(0, 0, degToRad(0.5 * o))};
          base.push_back(project(model, pose));
        }
      }
    }
    for (const BaseEntry16& e : base) {
      int seen = 0;
      for (const Point16& q : e.p) seen += isSeen(q);
      seenAtLeast9 += seen >= 9;
    }
    truth = project(model, {Vec3<double>(1310, 985, 512), Vec3<double>(0.004, -0.002, 1.85)});
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.3);
    std::uniform_real_distribution<double> radius(40, 265), angle(0, 2 * kPi<double>);
    bool missed = false;
    for (const Point16& q : truth.p) {
      if (!isSeen(q)) continue;
      if (!missed) {
        missed = true;
        continue;
      }
      frame.push(toPixels(q.x) + noise(rng), toPixels(q.y) + noise(rng));
    }
    for (int i = 0; i < 26; ++i) {
      const double r = radius(rng);
      const double a = angle(rng);
      frame.push(384 + r * std::cos(a), 288 + r * std::sin(a));
    }
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

std::optional<HausdorffKernel> kernelOrSkip(benchmark::State& state) {
  const auto isa = HausdorffIsa(state.range(0));
  std::optional<HausdorffKernel> k = HausdorffKernel::create(isa);
  if (!k) state.SkipWithError("instruction set not available on this machine");
  state.SetLabel(isaName(isa));
  return k;
}

// Full-base scan. range(1): 0 = no score limit (the list fills with the first entries, then
// tightens), else the limit in pixels. Ranks: 9 of the model's points, 8 of the frame's.
void BM_Scan(benchmark::State& state) {
  const std::optional<HausdorffKernel> k = kernelOrSkip(state);
  if (!k) return;
  const Scene& s = scene();
  ScanParams params{9, 8, kMaxDistSq};
  if (state.range(1) > 0) params.maxScoreSq = pixelsToDistSq(double(state.range(1)));
  ScanResult r;
  for (auto _ : state) {
    r = k->scan(s.base, s.frame.view(), params);
    benchmark::DoNotOptimize(r);
  }
  const double entries = double(s.base.size());
  state.SetItemsProcessed(state.iterations() * std::int64_t(entries));
  state.counters["ns_per_entry"] = benchmark::Counter(
      entries, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["entries"] = entries;
  state.counters["rank9_entries"] = s.seenAtLeast9;
  state.counters["frame_points"] = s.frame.size();
  // The nearest node is (1250, 1000) at 106 deg: entry (2 * 5 + 2) * 720 + 212 = 8852.
  state.counters["best_entry"] = r.count > 0 ? r.best[0].entry : -1;
  state.counters["best_px"] = r.count > 0 ? distSqToPixels(r.best[0].scoreSq) : -1;
}

// One symmetric distance between two 12-point sets, computed in full (no bound): the figure
// to hold against OpenCV's HausdorffDistanceExtractor.
void BM_Pair12x12(benchmark::State& state) {
  const std::optional<HausdorffKernel> k = kernelOrSkip(state);
  if (!k) return;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> coord(0, 12000), jitter(-40, 40);
  BaseEntry16 a, b;
  for (int i = 0; i < 12; ++i) {
    a.p[size_t(i)] = {std::int16_t(coord(rng)), std::int16_t(coord(rng))};
    b.p[size_t(i)] = {std::int16_t(a.p[size_t(i)].x + jitter(rng)),
                      std::int16_t(a.p[size_t(i)].y + jitter(rng))};
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(k->symmetricSq(a.view(), b.view()));
  }
}

// One entry against the frame (37 points), both ranked directions in full: the per-entry cost
// of the scan when no early exit helps.
void BM_PairEntryVsFrame(benchmark::State& state) {
  const std::optional<HausdorffKernel> k = kernelOrSkip(state);
  if (!k) return;
  const Scene& s = scene();
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.truth);
    benchmark::DoNotOptimize(k->partialSymmetricSq(s.truth.view(), s.frame.view(), 9, 8));
  }
}

void isaArgs(benchmark::internal::Benchmark* b) {
  for (HausdorffIsa isa :
       {HausdorffIsa::kScalar, HausdorffIsa::kSse41, HausdorffIsa::kAvx2, HausdorffIsa::kNeon}) {
    b->Arg(int(isa));
  }
}

void scanArgs(benchmark::internal::Benchmark* b) {
  for (int limit : {0, 10}) {
    for (HausdorffIsa isa :
         {HausdorffIsa::kScalar, HausdorffIsa::kSse41, HausdorffIsa::kAvx2, HausdorffIsa::kNeon}) {
      b->Args({int(isa), limit});
    }
  }
}

BENCHMARK(BM_Scan)->Apply(scanArgs)->ArgNames({"isa", "limit_px"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Pair12x12)->Apply(isaArgs)->ArgName("isa");
BENCHMARK(BM_PairEntryVsFrame)->Apply(isaArgs)->ArgName("isa");

}  // namespace
}  // namespace syclop
