// `syclop render`: a synthetic SYCLOP frame of a map seen from a pose (the simulator).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds the subcommand; `run` receives its action when it is chosen.
void addRenderCommand(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
