// `syclop experiment table4`: the paper's experiment (SPEC §7) on the recorded frames.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

void addExperimentCommand(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
