// A map folder, board/maps/<name>/: scene.obj + scene.mtl (Wavefront, world mm; a material's
// grey albedo is the mean of its Kd) and landmarks.csv (`id,x,y,z`, one header line).
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/map.hpp"
#include "syclop/hal/result.hpp"

namespace syclop {

// Loads and checks a whole map folder. Refused, with one line naming the file and line: a
// missing file, a vertex that is not three finite numbers, a face index out of range, a face
// before any `usemtl` or naming an unknown material, a Kd outside 0..1, no faces, no
// landmarks, a duplicate landmark id.
Result<Map> loadMap(const std::string& dir);

// scene.obj alone; its `mtllib` is looked up beside it.
Result<Scene> loadSceneObj(const std::string& objPath);

// landmarks.csv text; `name` stands for the file in error messages.
Result<std::vector<Landmark>> parseLandmarks(const std::string& text, const std::string& name);
Result<std::vector<Landmark>> loadLandmarks(const std::string& path);

// landmarks.csv text for `landmarks` (positions to 0.001 mm), with the square sizes when every
// landmark has them; parseLandmarks reads it back.
std::string formatLandmarks(const std::vector<Landmark>& landmarks);

}  // namespace syclop
