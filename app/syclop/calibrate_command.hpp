// `syclop calibrate`: the sensor file from images of the calibration box (paper §3, SPEC §6).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds the subcommand; `run` receives its action when it is chosen.
void addCalibrateCommand(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
