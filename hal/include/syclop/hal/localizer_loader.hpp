// Loading a localization engine from files (sensor, the map's landmarks, the image base) with
// one error line each, and its adapter to the firmware's FrameLocalizer interface.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/localization/localizer.hpp"
#include "syclop/formats/base_file.hpp"
#include "syclop/hal/frame_localizer.hpp"
#include "syclop/hal/worker_team.hpp"

namespace syclop {

struct LoadedLocalizer {
  SensorParams<double> sensor;
  std::vector<Landmark> landmarks;
  std::optional<MappedBase> mapped;  // the base file, or
  ImageBase built;                   // a base built in memory
  std::unique_ptr<WorkerTeam> team;  // the threads of the base scan (useThreads), or none
  std::unique_ptr<Localizer> localizer;

  // The base scan on n threads, the caller's and n - 1 started here (1: the caller's alone);
  // the results do not depend on it. At start-up: it allocates.
  void useThreads(int n);
};

// The base is held in memory while it is built and mapped whole on the robot (a Raspberry Pi
// with 1 GB or more); the office floor's is well under 1 MB.
inline constexpr double kMaxBaseBytes = 1e9;

// Refuses a base that, with the localizer's memory for it (Localizer::memoryBytes), takes more
// than kMaxBaseBytes, before anything is allocated for it: the error names `where` the grid came
// from and ends with `remedy`.
std::optional<Error> checkBaseSize(const BaseGrid& grid, const BaseGrid& cells,
                                   const std::string& where, const std::string& remedy);

// Builds a base on `threads` threads; with `progress`, shows a percentage on stderr while it
// runs.
ImageBase buildBaseParallel(const SensorModel<double>& sensor,
                            const std::vector<Landmark>& landmarks, const SightTest& sight,
                            const BaseGrid& grid, const BaseGrid& cells, int threads, bool progress,
                            const FloorTest& floor = {});

// Loads the map's landmarks and the base for `sensor`; an empty `basePath` builds the default
// base in memory instead, with the map's scene for occlusion (refused, like a base file, above
// kMaxBaseBytes).
Result<std::unique_ptr<LoadedLocalizer>> loadLocalizer(const SensorParams<double>& sensor,
                                                       const std::string& mapDir,
                                                       const std::string& basePath,
                                                       const LocalizerConfig& config = {});
Result<std::unique_ptr<LoadedLocalizer>> loadLocalizer(const std::string& sensorPath,
                                                       const std::string& mapDir,
                                                       const std::string& basePath,
                                                       const LocalizerConfig& config = {});

// The firmware's view of the engine. localize() allocates nothing.
class AlgoFrameLocalizer final : public FrameLocalizer {
 public:
  explicit AlgoFrameLocalizer(std::unique_ptr<LoadedLocalizer> engine)
      : engine_(std::move(engine)) {}
  FrameLocalization localize(const ImageView& frame, const PoseHint* prior) override;
  bool fallsBackItself() const override { return true; }  // Localizer::locate does
  int width() const override { return engine_->sensor.width; }
  int height() const override { return engine_->sensor.height; }

 private:
  std::unique_ptr<LoadedLocalizer> engine_;
};

// The report status for a localizer status.
PoseStatus poseStatusOf(LocalizeStatus status);

}  // namespace syclop
