// How the image base and the global search grow with the floor (issue 13): the office floor
// tiled 1 x 1, 2 x 2 and 4 x 4 (1x, 4x and 16x its area and landmarks, walls and all; the
// copies' landmark heights drawn anew), its base
// built on two threads, and the global search on points from the exact images of what is visible
// at random free positions. Counters: base_MB, build_s (with its BVH), localizer_MB, start_s
// (the localizer's start-up), global p50/p99 (us), the shares of right (valid) and wrong poses. Run
// by hand: `taskset -c 0,1 bench_scale` (about a minute).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "frame_timing.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop {
namespace {

constexpr double kTileX = 12100;  // the office floor and one wall's thickness
constexpr double kTileY = 8100;

// n x n copies of the office floor; every landmark's height drawn again (440..620 mm, as the
// generator draws them), or the copies would be the same place n^2 times over.
Map tiled(const Map& office, int n) {
  Map m;
  m.scene.materials = office.scene.materials;
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> height(440, 620);
  int id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Vec3<double> shift(i * kTileX, j * kTileY, 0);
      const auto first = std::uint32_t(m.scene.vertices.size());
      for (const Vec3<double>& v : office.scene.vertices) m.scene.vertices.push_back(v + shift);
      for (SceneTriangle t : office.scene.triangles) {
        for (std::uint32_t& v : t.v) v += first;
        m.scene.triangles.push_back(t);
      }
      for (Landmark l : office.landmarks) {
        l.id = ++id;
        l.position += shift;
        if (n > 1) l.position.z() = height(rng);
        m.landmarks.push_back(l);
      }
    }
  return m;
}

void BM_Scale(benchmark::State& state) {
  const int n = int(state.range(0));
  auto sensor = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
  auto office = loadMap(SYCLOP_OFFICE_MAP);
  if (!sensor || !office) {
    state.SkipWithError("sensor or office map missing (the tests/app build makes the map)");
    return;
  }
  const Map map = tiled(*office, n);
  const SensorModel<double> model(*sensor);
  for (auto _ : state) {
    auto t0 = bench::Clock::now();
    const Bvh bvh(map.scene);
    const BaseGrid grid = gridForLandmarks(map.landmarks);
    const BaseGrid cells = cellsForGrid(grid);
    const ImageBase base = buildBaseParallel(model, map.landmarks, sceneSight(model, bvh), grid,
                                             cells, 2, false, floorTest(bvh, grid.z));
    state.counters["build_s"] = bench::microsSince(t0) / 1e6;
    state.counters["base_MB"] = baseBytes(grid, cells) / 1e6;
    state.counters["landmarks"] = double(map.landmarks.size());
    t0 = bench::Clock::now();
    Localizer loc(model, map.landmarks, base.view(), LocalizerConfig{});
    state.counters["start_s"] = bench::microsSince(t0) / 1e6;
    state.counters["localizer_MB"] = Localizer::memoryBytes(grid, LocalizerConfig{}) / 1e6;
    // Random free positions over the whole tiled floor, level, any heading; the points are the
    // exact images of what the base's sight test accepts there.
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> x(200, n * kTileX - 300), y(200, n * kTileY - 300),
        rz(-kPi<double>, kPi<double>);
    bench::Samples global;
    int tried = 0;
    int valid = 0;
    int wrong = 0;
    std::vector<ImagePoint> points;
    while (tried < 40) {
      Pose<double> p;
      p.t << x(rng), y(rng), grid.z;
      p.r << 0, 0, rz(rng);
      if (!isFreeFloor(bvh, p.t.head<2>(), grid.z, 250)) continue;
      points.clear();
      for (const Landmark& l : map.landmarks) {
        Vec2<double> px;
        if (landmarkSight(model, bvh, p, l, {}, &px) == Sight::kVisible)
          points.push_back({float(px.x()), float(px.y()), 1000});
      }
      if (points.size() < 8) continue;
      ++tried;
      const auto t1 = bench::Clock::now();
      const LocalizeResult r = loc.locatePoints(points);
      global.add(bench::microsSince(t1));
      const bool right = (r.pose.t - p.t).head<2>().norm() < 5;
      valid += r.valid && right;
      wrong += r.valid && !right;
    }
    state.counters["valid"] = double(valid) / tried;
    state.counters["wrong"] = double(wrong) / tried;
    global.report(state, "global");
  }
}

BENCHMARK(BM_Scale)->Arg(1)->Arg(2)->Arg(4)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace syclop
