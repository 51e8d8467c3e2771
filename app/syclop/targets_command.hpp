// `syclop targets`: a PDF of every landmark's 2x2 checker target at true size, to print.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds the subcommand; `run` receives its action when it is chosen.
void addTargetsCommand(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
