// Points the mirror does not show are reported as such by both models, never as pixels.
#include <gtest/gtest.h>

#include "model_fixtures.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

struct Case {
  const char* what;
  Vec3<double> cone;  // cone frame, mm
  Visibility expected;
};

// Property: points inside the mirror, behind it, at the apex, on the axis below it, reflected
// from beyond the rim or from below the apex are not seen, with the stated reason, by the
// virtual-point model and by the exact model.
TEST(Visibility, UnseenPointsAreReported) {
  const std::vector<Case> cases = {
      {"at the apex", {0, 0, 0}, Visibility::kBehindMirror},
      {"inside the mirror", {10, 5, 40}, Visibility::kBehindMirror},
      {"above the mirror, on the axis", {0, 0, 900}, Visibility::kBehindMirror},
      {"behind the mirror, above the base", {30, -20, 400}, Visibility::kBehindMirror},
      {"on the axis below the apex", {0, 0, -100}, Visibility::kOnAxis},
      // Far above the horizon: the mirror point would lie above the rim.
      {"reflected from beyond the rim", {2000, 0, 1500}, Visibility::kOffMirror},
      // Steeply below: the reflection would come from below the apex.
      {"reflected from below the apex", {300, 0, -2000}, Visibility::kOffMirror},
  };
  const SensorModel<double> m(test::paperSensor());
  for (const Case& c : cases) {
    Vec2<double> px(-7, -7);
    EXPECT_EQ(projectVirtualCone(m, c.cone, &px), c.expected)
        << c.what << ": virtual model says " << visibilityName(projectVirtualCone(m, c.cone, &px));
    EXPECT_EQ(projectExactCone(m, c.cone, &px), c.expected)
        << c.what << ": exact model says " << visibilityName(projectExactCone(m, c.cone, &px));
    EXPECT_EQ(px, Vec2<double>(-7, -7)) << c.what << ": a pixel was written";
  }
}

// Property: pixels outside the mirror disc back-project to nothing (they see the housing).
TEST(Visibility, PixelsOffTheMirrorHaveNoRay) {
  const SensorModel<double> m(test::paperSensor());
  Ray<double> ray;
  EXPECT_FALSE(backProjectCone(m, Vec2<double>(0, 0), &ray));
  EXPECT_FALSE(backProjectCone(m, Vec2<double>(767, 575), &ray));
  EXPECT_FALSE(backProjectCone(m, Vec2<double>(384 + 290, 288), &ray));
  EXPECT_TRUE(backProjectCone(m, Vec2<double>(384 + 200, 288), &ray));
}

}  // namespace
}  // namespace syclop
