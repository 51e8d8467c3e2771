// The one place the firmware builds its localization engine (the algo engine behind its adapter).
#pragma once

#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/hal/frame_localizer.hpp"
#include "syclop/hal/log.hpp"

namespace syclop {

struct LocalizerSetup {
  SensorParams<double> sensor;  // from sensor.file
  std::string mapDir;           // map.dir
  std::string baseFile;         // map.base
  double searchBudgetMs = 0;    // LocalizerConfig::searchBudgetMs (0: none)
  int threads = 1;              // LoadedLocalizer::useThreads
};

// Builds the engine with all its memory (image base mapped, workspaces sized): loadLocalizer()
// behind AlgoFrameLocalizer; the loader's error for a map or base it cannot use.
Result<std::unique_ptr<FrameLocalizer>> createLocalizer(const LocalizerSetup& setup, Log& log);

}  // namespace syclop
