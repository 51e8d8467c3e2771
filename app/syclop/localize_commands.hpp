// `syclop base build` and `syclop locate`: the image base and the localization on frames.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

void addLocalizeCommands(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
