// Localization engine construction: the algo engine behind the FrameLocalizer interface.
#include "localizer_factory.hpp"

#include "syclop/hal/localizer_loader.hpp"

namespace syclop {

Result<std::unique_ptr<FrameLocalizer>> createLocalizer(const LocalizerSetup& setup, Log& log) {
  LocalizerConfig config;
  config.searchBudgetMs = setup.searchBudgetMs;
  auto engine = loadLocalizer(setup.sensor, setup.mapDir, setup.baseFile, config);
  if (!engine) return engine.error();
  (*engine)->useThreads(setup.threads);
  const int threads = (*engine)->team ? (*engine)->team->shares() : 1;  // those started
  log.printf(LogLevel::kInfo,
             "localizer: %zu landmarks, base %s, fallback searches within %.0f ms, global search "
             "on %d thread%s",
             (*engine)->landmarks.size(),
             setup.baseFile.empty() ? "built in memory" : setup.baseFile.c_str(),
             setup.searchBudgetMs, threads, threads == 1 ? "" : "s");
  return std::unique_ptr<FrameLocalizer>(std::make_unique<AlgoFrameLocalizer>(std::move(*engine)));
}

}  // namespace syclop
