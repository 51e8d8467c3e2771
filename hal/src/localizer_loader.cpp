// Loading a localization engine from files; its adapter to the firmware interface.
#include "syclop/hal/localizer_loader.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop {

Result<std::vector<Landmark>> loadLocalizerLandmarks(const std::string& mapDir) {
  auto landmarks = loadMapLandmarks(mapDir);
  if (!landmarks) return landmarks.error();
  if (landmarks->size() > size_t(kEntryPoints))
    return Error{mapDir + ": " + std::to_string(landmarks->size()) + " landmarks, at most " +
                 std::to_string(kEntryPoints) + " are supported"};
  return landmarks;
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
  auto landmarks = loadLocalizerLandmarks(mapDir);
  if (!landmarks) return landmarks.error();
  auto s = std::make_unique<LoadedLocalizer>();
  s->sensor = sensor;
  s->landmarks = std::move(*landmarks);
  const SensorModel<double> model(s->sensor);
  ImageBaseView view;
  if (!basePath.empty()) {
    auto base = MappedBase::open(basePath, sensorDigest(s->sensor), landmarkDigest(s->landmarks));
    if (!base) return base.error();
    if (base->info().landmarkCount != int(s->landmarks.size()))
      return Error{basePath + ": built for " + std::to_string(base->info().landmarkCount) +
                   " landmarks, the map has " + std::to_string(s->landmarks.size())};
    s->mapped.emplace(std::move(*base));
    view = s->mapped->view();
  } else {
    const BaseGrid grid = gridForLandmarks(s->landmarks);
    if (auto tooLarge = checkBaseSize(grid, mapDir + " (its landmarks' extent, no base file)",
                                      "build a base file with syclop base build and a larger "
                                      "--grid or --orient-step"))
      return *tooLarge;
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    s->built = buildBaseParallel(model, s->landmarks, grid, threads, false);
    view = {grid, int(s->landmarks.size()), s->built};
  }
  s->localizer = std::make_unique<Localizer>(model, s->landmarks, view, config);
  return s;
}

std::optional<Error> checkBaseSize(const BaseGrid& grid, const std::string& where,
                                   const std::string& remedy) {
  const double entries = double(grid.entryCount());
  const double bytes = entries * double(sizeof(BaseEntry16));
  if (bytes <= kMaxBaseBytes) return std::nullopt;
  char text[160];
  std::snprintf(text, sizeof text,
                ": a base of %.0f entries (%.1f GB), more than the %.0f GB allowed; ", entries,
                bytes / 1e9, kMaxBaseBytes / 1e9);
  return Error{where + text + remedy};
}

std::vector<BaseEntry16> buildBaseParallel(const SensorModel<double>& sensor,
                                           const std::vector<Landmark>& landmarks,
                                           const BaseGrid& grid, int threads, bool progress) {
  std::vector<BaseEntry16> entries(grid.entryCount());
  // Threads take one position (all its orientations) at a time.
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  const std::size_t chunk = std::size_t(grid.orientations);
  const auto work = [&] {
    for (;;) {
      const std::size_t begin = next.fetch_add(chunk);
      if (begin >= entries.size()) return;
      const std::size_t end = std::min(entries.size(), begin + chunk);
      buildBaseEntries(sensor, landmarks, grid, begin, end, &entries[begin]);
      done += end - begin;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(work);
  while (progress && done < entries.size()) {
    std::fprintf(stderr, "\rbuilding image base: %5.1f %% (%zu / %zu entries)",
                 100.0 * double(done) / double(entries.size()), std::size_t(done), entries.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (std::thread& t : pool) t.join();
  if (progress) std::fprintf(stderr, "\r%70s\r", "");
  return entries;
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
