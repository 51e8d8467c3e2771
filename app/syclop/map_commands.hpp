// `syclop map survey` and `syclop map check`: a map's landmark positions refined from frames,
// and a map checked against frames.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

void addMapCommands(CLI::App& app, std::function<int()>* run);

}  // namespace syclop::cli
