// A map folder, board/maps/<name>/: either floorplan.txt alone (floorplan_file.hpp), or
// scene.obj + scene.mtl (Wavefront, world mm; a material's
// grey albedo is the mean of its Kd) and landmarks.csv, one header line, then one landmark a
// line, either
//   id,x,y,z                      the landmark point (mm, world frame); its target size unknown
//   id,x,y,z,square_w,square_h    and one square of its 2x2 checker target, width along the
//                                 wall and height (mm, each 5..2000)
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

inline constexpr const char* kFloorPlanFile = "floorplan.txt";

// Loads and checks a whole map folder: the floor plan when the folder has floorplan.txt (and
// then neither scene.obj nor landmarks.csv, which is refused), else the OBJ map. Refused, with one
// line naming the file and line: a missing file, a vertex that is not three finite numbers, a
// vertex or landmark coordinate beyond kMaxMapCoordinateMm, a face index out of range, a face
// before any `usemtl` or naming an unknown material, a Kd outside 0..1, no faces, no landmarks, a
// duplicate landmark id, a square size out of range.
Result<Map> loadMap(const std::string& dir);

// The landmarks of a map folder, as loadMap finds them, without loading an OBJ scene.
Result<std::vector<Landmark>> loadMapLandmarks(const std::string& dir);

// scene.obj alone; its `mtllib` is looked up beside it.
Result<Scene> loadSceneObj(const std::string& objPath);

// The text of the material file an OBJ's `mtllib` line names (the name as written there).
using MtlReader = std::function<Result<std::string>(const std::string& mtllib)>;

// scene.obj text, checked as loadSceneObj does; `objPath` stands for the file in messages and
// its folder for the material file's, whose text comes from readMtl.
Result<Scene> parseSceneObj(const std::string& objText, const std::string& objPath,
                            const MtlReader& readMtl);

// Every map coordinate (OBJ vertex, landmark; mm, world frame) is within this of the origin
// on each axis: 100 m, as in a floor plan, and well inside float, in which the scene is kept.
constexpr double kMaxMapCoordinateMm = 100000;

// Landmark ids are 0..kMaxLandmarkId.
constexpr long kMaxLandmarkId = 1000000;

// The range of a target square's side, width or height (mm): what a printed target can be.
constexpr double kMinSquareMm = 5;
constexpr double kMaxSquareMm = 2000;

// Why `mm` is not a usable square side (finite and kMinSquareMm..kMaxSquareMm), or nothing.
std::optional<std::string> checkSquareSize(double mm);

// landmarks.csv text; `name` stands for the file in error messages.
Result<std::vector<Landmark>> parseLandmarks(const std::string& text, const std::string& name);
Result<std::vector<Landmark>> loadLandmarks(const std::string& path);

// landmarks.csv text for `landmarks` (positions to 0.001 mm), with the square sizes when every
// landmark has them; parseLandmarks reads it back.
std::string formatLandmarks(const std::vector<Landmark>& landmarks);

}  // namespace syclop
