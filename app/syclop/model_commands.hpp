// `syclop project` and `syclop backproject`: the sensor model on points read from stdin.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds the subcommands; `run` receives the chosen command's action.
void addModelCommands(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
