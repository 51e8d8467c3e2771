// `syclop experiment robustness`: the localizer on degraded frames of the paper's room.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds `robustness` under the `experiment` command.
void addRobustnessCommand(CLI::App& experiment, std::function<int()>* run);

}  // namespace syclop::cli
