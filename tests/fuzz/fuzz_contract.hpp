// What every fuzz target checks of a parser's answer: a refusal is one line that names the file,
// and a broken contract stops the run (std::abort, which libFuzzer reports as a crash).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop::fuzz {

// Aborts unless `holds`: the check libFuzzer turns into a reported crash with its input.
inline void require(bool holds) {
  if (!holds) std::abort();
}

// A refusal names the file first and stays on one line, as the host tools print it.
inline void requireOneLineError(const Error& error, const std::string& name) {
  require(error.message.rfind(name, 0) == 0);
  require(error.message.find('\n') == std::string::npos);
}

// The input as text through parse(text, name): the accepted value, or nothing once the refusal
// is checked to be one line naming `name`.
template <typename Parse>
auto acceptedOrRefused(const std::uint8_t* data, std::size_t size, const std::string& name,
                       Parse&& parse) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto result = parse(text, name);
  using Value = std::decay_t<decltype(*result)>;
  if (!result) {
    requireOneLineError(result.error(), name);
    return std::optional<Value>();
  }
  return std::optional<Value>(std::move(*result));
}

// The Scene invariant of a loaded map: every index in range, every vertex finite and within
// maxCoordinateMm on each axis, every albedo 0..1.
inline void requireValidScene(const Scene& scene, double maxCoordinateMm) {
  for (const Vec3<double>& v : scene.vertices)
    require(v.allFinite() && v.cwiseAbs().maxCoeff() <= maxCoordinateMm);
  for (const Material& m : scene.materials) require(m.albedo >= 0 && m.albedo <= 1);
  for (const SceneTriangle& t : scene.triangles) {
    require(t.material < scene.materials.size());
    for (const std::uint32_t i : t.v) require(i < scene.vertices.size());
  }
}

// Landmarks as a map holds them: at least one, ids unique and 0..kMaxLandmarkId, positions within
// maxCoordinateMm on each axis, each target square either unknown (0) or of a valid size.
inline void requireValidLandmarks(const std::vector<Landmark>& landmarks, double maxCoordinateMm) {
  require(!landmarks.empty());
  std::set<int> ids;
  for (const Landmark& l : landmarks) {
    require(l.id >= 0 && l.id <= kMaxLandmarkId && ids.insert(l.id).second);
    require(l.position.allFinite() && l.position.cwiseAbs().maxCoeff() <= maxCoordinateMm);
    const bool sized = l.squareWidthMm != 0 || l.squareHeightMm != 0;
    if (sized) require(!checkSquareSize(l.squareWidthMm) && !checkSquareSize(l.squareHeightMm));
  }
}

}  // namespace syclop::fuzz
