// `syclop`: host tools for the SYCLOP sensor (model, and later simulator, base, calibration).
#include <CLI/CLI.hpp>

#include <functional>

#include "calibrate_command.hpp"
#include "cli_common.hpp"
#include "experiment_command.hpp"
#include "localize_commands.hpp"
#include "map_commands.hpp"
#include "model_commands.hpp"
#include "render_command.hpp"
#include "targets_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{"SYCLOP host tools: sensor model, simulation, image base, calibration, targets"};
  app.require_subcommand(1);
  std::function<int()> run;
  syclop::cli::addModelCommands(app, &run);
  syclop::cli::addRenderCommand(app, &run);
  syclop::cli::addLocalizeCommands(app, &run);
  syclop::cli::addExperimentCommand(app, &run);
  syclop::cli::addCalibrateCommand(app, &run);
  syclop::cli::addMapCommands(app, &run);
  syclop::cli::addTargetsCommand(app, &run);
  if (const std::optional<int> done = syclop::cli::parseCommandLine(app, argc, argv)) return *done;
  return run ? run() : 0;
}
