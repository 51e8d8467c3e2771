// landmarkSight: what the sensor at a pose can use - a landmark in the mirror, its target large
// enough, and no wall in between - against the exact model and hand-placed walls.
#include <gtest/gtest.h>

#include "../model_fixtures.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"

namespace syclop {
namespace {

// A vertical wall from (x0, y0) to (x1, y1), floor to 2500 mm: two triangles.
void addWall(Scene* s, double x0, double y0, double x1, double y1) {
  const std::uint32_t first = std::uint32_t(s->vertices.size());
  s->vertices.push_back({x0, y0, 0});
  s->vertices.push_back({x1, y1, 0});
  s->vertices.push_back({x1, y1, 2500});
  s->vertices.push_back({x0, y0, 2500});
  if (s->materials.empty()) s->materials.push_back({"wall", 0.8f});
  s->triangles.push_back({{first, first + 1, first + 2}, 0});
  s->triangles.push_back({{first, first + 2, first + 3}, 0});
}

class LandmarkSight : public ::testing::Test {
 protected:
  SensorModel<double> sensor{test::paperSensor()};
  Pose<double> pose{Vec3<double>(0, 0, 511.5), Vec3<double>(0, 0, 0.3)};
  Landmark landmark{1, Vec3<double>(2000, 500, 560), 0, 0};
};

TEST_F(LandmarkSight, InTheOpenItIsVisibleAtItsExactImage) {
  const Bvh none;
  Vec2<double> px;
  ASSERT_EQ(landmarkSight(sensor, none, pose, landmark, {}, &px), Sight::kVisible);
  Vec2<double> exact;
  ASSERT_EQ(projectExact(sensor, PoseTransform<double>(pose), landmark.position, &exact),
            Visibility::kSeen);
  EXPECT_LT((px - exact).norm(), 1e-9);
}

TEST_F(LandmarkSight, AWallBetweenHidesIt) {
  Scene scene;
  addWall(&scene, 1000, -1000, 1000, 2000);  // across the line of sight
  EXPECT_EQ(landmarkSight(sensor, Bvh(scene), pose, landmark), Sight::kHidden);
}

TEST_F(LandmarkSight, ItsOwnWallBehindItDoesNotHideIt) {
  Scene scene;
  // The target's wall 1 mm behind the landmark point (how maps place targets), and a wall
  // beside the line of sight.
  addWall(&scene, 2001, -1000, 2001, 2000);
  addWall(&scene, 0, 800, 1500, 800);
  EXPECT_EQ(landmarkSight(sensor, Bvh(scene), pose, landmark), Sight::kVisible);
}

TEST_F(LandmarkSight, SeenFromBehindItsWallItIsHidden) {
  Scene scene;
  // The same landmark 1 mm in front of a 100 mm wall whose front faces away from the sensor.
  addWall(&scene, 1999, -1000, 1999, 2000);
  addWall(&scene, 1899, -1000, 1899, 2000);
  EXPECT_EQ(landmarkSight(sensor, Bvh(scene), pose, landmark), Sight::kHidden);
}

TEST_F(LandmarkSight, FarAwayItsSquaresAreTooSmallUnlessTheyAreLarge) {
  const Bvh none;
  Landmark far = landmark;
  far.position = Vec3<double>(12000, 0, 560);
  EXPECT_EQ(landmarkSight(sensor, none, pose, far), Sight::kTooSmall);
  far.squareWidthMm = 1000;
  double span = 0;
  EXPECT_EQ(landmarkSight(sensor, none, pose, far, {}, nullptr, &span), Sight::kVisible);
  EXPECT_LT(span, 6);  // its squares' height, 60 mm: reported, not required
  far.squareHeightMm = 120;
  double taller = 0;
  EXPECT_EQ(landmarkSight(sensor, none, pose, far, {}, nullptr, &taller), Sight::kVisible);
  EXPECT_GT(taller, span);
  // The 6 px rule moves the limit: 1 px lets the 130 mm square be found there.
  SightOptions loose;
  loose.minSquarePx = 1;
  far.squareWidthMm = far.squareHeightMm = 0;
  EXPECT_EQ(landmarkSight(sensor, none, pose, far, loose), Sight::kVisible);
}

TEST_F(LandmarkSight, OutsideTheMirrorsViewItIsNotOnTheMirror) {
  const Bvh none;
  Landmark above = landmark;
  above.position = Vec3<double>(100, 0, 5000);  // almost straight up
  EXPECT_EQ(landmarkSight(sensor, none, pose, above), Sight::kOffMirror);
  EXPECT_STREQ(sightName(Sight::kOffMirror), "not on the mirror");
}

// Property: a target is judged in its wall's plane: seen down the wall it is 8 times narrower
// than the same target facing the sensor at that distance, and too small, while that one is not.
TEST_F(LandmarkSight, SeenObliquelyDownItsWallItIsTooSmall) {
  Landmark l = landmark;
  l.squareWidthMm = 200;
  l.squareHeightMm = 90;
  l.position = Vec3<double>(4000, 499, 560);
  Scene along;  // the wall y = 500, the target 1 mm in front of it
  addWall(&along, 0, 500, 6000, 500);
  EXPECT_EQ(landmarkSight(sensor, Bvh(along), pose, l), Sight::kTooSmall);
  Scene facing;  // the wall x = 4001, facing the sensor
  addWall(&facing, 4001, -1000, 4001, 2000);
  EXPECT_EQ(landmarkSight(sensor, Bvh(facing), pose, l), Sight::kVisible);
}

}  // namespace
}  // namespace syclop
