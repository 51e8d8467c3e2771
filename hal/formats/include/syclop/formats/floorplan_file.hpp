// A map from a floor plan and a tape measure: floorplan.txt (board/maps/README.md, "Floor-plan
// maps"), from which the scene for rendering and occlusion and the landmark list are built.
//
// Line-oriented, words separated by blanks, '#' starts a comment; mm, world frame (x, y on the
// floor, z up, the floor at z = 0):
//   wall X1 Y1 X2 Y2 HEIGHT [THICKNESS]
//       The segment is the wall face that was measured, on the room's side: walking from
//       (X1, Y1) to (X2, Y2) the room is on the left and the wall's body (THICKNESS, default
//       100 mm) on the right; the wall stands from the floor to HEIGHT. A door is a gap between
//       two walls.
//   landmark ID X Y Z [SQUARE_W SQUARE_H]
//       The centre of a 2x2 checker target (black squares top left and bottom right, seen from
//       in front), as measured on a wall face: within 20 mm of one of a wall's two long faces,
//       which gives its normal, with the whole target on that face. One square is SQUARE_W
//       along the wall by SQUARE_H (default 130 x 60 mm, 5..2000 each).
// The target is drawn 1 mm in front of its face (a ray tracer cannot order coplanar surfaces),
// and the landmark point is the target's centre on that front plane.
#pragma once

#include <string>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

// The ranges and defaults of the format (mm).
inline constexpr double kFloorPlanMaxCoordinateMm = 100000;  // |x|, |y|, |z|, wall height
inline constexpr double kFloorPlanMinWallLengthMm = 10;
inline constexpr double kFloorPlanMaxThicknessMm = 10000;
inline constexpr double kFloorPlanDefaultThicknessMm = 100;
inline constexpr double kFloorPlanDefaultSquareWidthMm = 130;
inline constexpr double kFloorPlanDefaultSquareHeightMm = 60;
// The most a measured landmark may be off its wall face, along the face's normal.
inline constexpr double kFloorPlanOnWallToleranceMm = 20;
// What the scene is built with: targets in front of their faces, the enclosure beyond the
// walls' extent and above the highest wall.
inline constexpr double kFloorPlanTargetFrontMm = 1;
inline constexpr double kFloorPlanEnclosureMarginMm = 1000;

// The scene's materials (grey albedo): the floor, the walls, the targets' squares, and the
// enclosure, a closed box (walls and a ceiling) kFloorPlanEnclosureMarginMm outside the walls'
// extent and above the highest, so that no ray leaves the scene.
inline constexpr float kFloorPlanFloorAlbedo = 0.35f;
inline constexpr float kFloorPlanWallAlbedo = 0.8f;
inline constexpr float kFloorPlanBlackAlbedo = 0.06f;
inline constexpr float kFloorPlanWhiteAlbedo = 0.88f;
inline constexpr float kFloorPlanEnclosureAlbedo = 0.6f;

// The map a floor plan describes. Refused with one line "NAME:LINE: what is wrong": an unknown
// keyword, a wrong number of values, a value that is not a finite number or is out of its
// range, a wall shorter than 10 mm, a duplicate landmark id, a landmark on no wall face, a target
// that does not fit on its face or overlaps another one; "NAME: ..." for no walls or no landmarks.
Result<Map> parseFloorPlan(const std::string& text, const std::string& name);
Result<Map> loadFloorPlan(const std::string& path);

}  // namespace syclop
