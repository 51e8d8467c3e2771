// A localization map (a board/maps/<name>/ folder): the scene and the landmarks on it.
#pragma once

#include <cstddef>
#include <vector>

#include "syclop/algo/core/scene.hpp"

namespace syclop {

// A 3-D point the localizer looks for (in paper-lab, the centre of a 2x2 checker target).
struct Landmark {
  int id = 0;
  Vec3<double> position = Vec3<double>::Zero();  // mm, world frame
  // One square of its 2x2 checker target, width along the wall and height (mm); 0 when the map
  // does not say (landmarks.csv without the optional square_w,square_h columns).
  double squareWidthMm = 0;
  double squareHeightMm = 0;
};

// The most landmarks a map holds (a building's floor; issue 13). The map files refuse one more on
// the line that brings it, before anything is built; the image base indexes them in 16 bits.
inline constexpr std::size_t kMaxMapLandmarks = 4096;

struct Map {
  Scene scene;
  std::vector<Landmark> landmarks;  // ids unique, at least one
};

}  // namespace syclop
