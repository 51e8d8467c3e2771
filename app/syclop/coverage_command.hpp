// `syclop map coverage`: for the person who places the landmarks, how well every position of
// the floor can be localized with a map: how many landmarks the sensor sees there (in the
// mirror, large enough, not hidden by the scene) and the planar sigma the pose solver's
// covariance predicts from them, drawn as a heat map on the floor plan, with the places where
// localization is impossible or weak listed.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace syclop::cli {

// Adds `coverage` under the `map` command.
void addCoverageCommand(CLI::App& map, std::function<int()>* run);

}  // namespace syclop::cli
