// Loading a localization engine from files; its adapter to the firmware interface.
#include "syclop/hal/localizer_loader.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop {

void LoadedLocalizer::useThreads(int n) {
  localizer->useRunner(nullptr);
  team.reset();
  if (n > 1) {
    team = std::make_unique<WorkerTeam>(n);
    localizer->useRunner(team.get());
  }
}

Result<std::unique_ptr<LoadedLocalizer>> loadLocalizer(const std::string& sensorPath,
                                                       const std::string& mapDir,
                                                       const std::string& basePath,
                                                       const LocalizerConfig& config) {
  auto sensor = loadSensorFile(sensorPath);
  if (!sensor) return sensor.error();
  return loadLocalizer(*sensor, mapDir, basePath, config);
}

Result<std::unique_ptr<LoadedLocalizer>> loadLocalizer(const SensorParams<double>& sensor,
                                                       const std::string& mapDir,
                                                       const std::string& basePath,
                                                       const LocalizerConfig& config) {
  auto s = std::make_unique<LoadedLocalizer>();
  s->sensor = sensor;
  const SensorModel<double> model(s->sensor);
  ImageBaseView view;
  if (!basePath.empty()) {
    auto landmarks = loadMapLandmarks(mapDir);
    if (!landmarks) return landmarks.error();
    s->landmarks = std::move(*landmarks);
    auto base = MappedBase::open(basePath, sensorDigest(s->sensor), landmarkDigest(s->landmarks));
    if (!base) return base.error();
    if (base->info().landmarkCount != int(s->landmarks.size()))
      return Error{basePath + ": built for " + std::to_string(base->info().landmarkCount) +
                   " landmarks, the map has " + std::to_string(s->landmarks.size())};
    s->mapped.emplace(std::move(*base));
    view = s->mapped->view();
  } else {
    // The size first: a map too large is refused before its scene is read.
    auto landmarks = loadMapLandmarks(mapDir);
    if (!landmarks) return landmarks.error();
    const BaseGrid grid = gridForLandmarks(*landmarks);
    const BaseGrid cells = cellsForGrid(grid);
    if (auto tooLarge =
            checkBaseSize(grid, cells, mapDir + " (its landmarks' extent, no base file)",
                          "build a base file with syclop base build and a larger --grid"))
      return *tooLarge;
    auto map = loadMap(mapDir);
    if (!map) return map.error();
    s->landmarks = std::move(map->landmarks);
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    const Bvh bvh(map->scene);
    s->built = buildBaseParallel(model, s->landmarks, sceneSight(model, bvh), grid, cells, threads,
                                 false, floorTest(bvh, grid.z));
    view = s->built.view();
  }
  s->localizer = std::make_unique<Localizer>(model, s->landmarks, view, config);
  return s;
}

std::optional<Error> checkBaseSize(const BaseGrid& grid, const BaseGrid& cells,
                                   const std::string& where, const std::string& remedy) {
  const double bytes = baseBytes(grid, cells) + Localizer::memoryBytes(grid, LocalizerConfig{});
  if (bytes <= kMaxBaseBytes) return std::nullopt;
  char text[240];
  std::snprintf(text, sizeof text,
                ": a base of %.0f positions and %.0f cells and its localizer take %.1f GB, more "
                "than the %.0f GB allowed; ",
                double(grid.positionCount()), double(cells.positionCount()), bytes / 1e9,
                kMaxBaseBytes / 1e9);
  return Error{where + text + remedy};
}

ImageBase buildBaseParallel(const SensorModel<double>& sensor,
                            const std::vector<Landmark>& landmarks, const SightTest& sight,
                            const BaseGrid& grid, const BaseGrid& cells, int threads, bool progress,
                            const FloorTest& floor) {
  ImageBase base = ImageBase::empty(grid, cells, int(landmarks.size()));
  const std::size_t items = base.workCount();
  // Threads take a few positions or cells at a time; the positions first (the cells read what
  // they see).
  constexpr std::size_t kChunk = 16;
  std::atomic<std::size_t> done{0};
  for (const auto& [first, last] :
       {std::pair{std::size_t(0), base.positionItems()}, std::pair{base.positionItems(), items}}) {
    std::atomic<std::size_t> next{first};
    const auto work = [&] {
      for (;;) {
        const std::size_t begin = next.fetch_add(kChunk);
        if (begin >= last) return;
        const std::size_t end = std::min(last, begin + kChunk);
        buildBaseItems(sensor, landmarks, sight, floor, begin, end, &base);
        done += end - begin;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(work);
    while (progress && done < last) {
      std::fprintf(stderr, "\rbuilding image base: %5.1f %% (%zu / %zu positions and cells)",
                   100.0 * double(done) / double(items), std::size_t(done), items);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (std::thread& t : pool) t.join();
  }
  if (progress) std::fprintf(stderr, "\r%78s\r", "");
  return base;
}

}  // namespace syclop

namespace syclop {

PoseStatus poseStatusOf(LocalizeStatus status) {
  switch (status) {
    case LocalizeStatus::kOk:
      return PoseStatus::kOk;
    case LocalizeStatus::kBadFrame:
      return PoseStatus::kCorruptFrame;
    case LocalizeStatus::kTooFewPoints:
      return PoseStatus::kTooFewPoints;
    case LocalizeStatus::kNoMatch:
      return PoseStatus::kNoMatch;
    case LocalizeStatus::kAmbiguous:
      return PoseStatus::kAmbiguous;
    case LocalizeStatus::kDiverged:
    case LocalizeStatus::kIllPosed:
      return PoseStatus::kDiverged;
    case LocalizeStatus::kHighRms:
      return PoseStatus::kHighRms;
  }
  return PoseStatus::kInternalError;
}

FrameLocalization AlgoFrameLocalizer::localize(const ImageView& frame, const PoseHint* prior) {
  const LocalizeResult r = engine_->localizer->locate(frame, prior ? &prior->pose : nullptr);
  FrameLocalization f;
  f.valid = r.valid;
  f.status = r.valid ? PoseStatus::kOk : poseStatusOf(r.status);
  if (!r.valid && f.status == PoseStatus::kOk) f.status = PoseStatus::kInternalError;
  f.pose = r.pose;
  f.covariance = r.covariance;
  f.rmsPx = r.rmsPx;
  f.inliers = r.inliers;
  f.extracted = r.extracted;
  f.tracked = r.tracked;
  f.stageNs[int(LocalizeStage::kExtract)] = MonoNs(r.extractUs * 1e3);
  f.stageNs[int(LocalizeStage::kMatch)] = MonoNs(r.searchUs * 1e3);
  f.stageNs[int(LocalizeStage::kRefine)] = MonoNs((r.refineUs + r.solveUs) * 1e3);
  return f;
}

}  // namespace syclop
