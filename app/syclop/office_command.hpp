// `syclop experiment office`: the localizer on the office floor (issue 13), a drive through its
// doorways tracked frame to frame, a kidnap, and random poses in every room.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace syclop::cli {

// Adds `office` under the `experiment` command.
void addOfficeCommand(CLI::App& experiment, std::function<int()>* run);

}  // namespace syclop::cli
