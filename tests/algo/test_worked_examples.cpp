// SPEC §5: the worked examples of the default sensor, reproduced by the model.
#include <gtest/gtest.h>

#include "model_fixtures.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

Pose<double> pose(double x, double y, double z, double rx, double ry, double rz) {
  Pose<double> p;
  p.t << x, y, z;
  p.r << degToRad(rx), degToRad(ry), degToRad(rz);
  return p;
}

struct Example {
  Vec3<double> world;
  bool seen;
  Vec2<double> pixel;
};

void expectExamples(const Pose<double>& p, const std::vector<Example>& examples) {
  const SensorModel<double> model(test::paperSensor());
  const PoseTransform<double> tf(p);
  for (const Example& e : examples) {
    Vec2<double> px(-1, -1);
    const Visibility vis = projectVirtual(model, tf, e.world, &px);
    SCOPED_TRACE(testing::Message() << "P = " << e.world.transpose());
    ASSERT_EQ(vis == Visibility::kSeen, e.seen) << visibilityName(vis);
    if (e.seen) {
      EXPECT_NEAR(px.x(), e.pixel.x(), 1e-3);
      EXPECT_NEAR(px.y(), e.pixel.y(), 1e-3);
    }
  }
}

// Property: the model reproduces the five §5 points of the first pose to 1e-3 px, including the
// two that the mirror does not show.
TEST(WorkedExamples, FirstPose) {
  expectExamples(pose(1000, 900, 513, 0, 0, 106), {{{2000, 900, 513}, true, {350.8507, 138.2046}},
                                                   {{1000, 2000, 450}, true, {494.8264, 255.0796}},
                                                   {{300, 300, 600}, true, {297.4653, 491.5441}},
                                                   {{1000, 900, 1500}, false, {}},
                                                   {{1100, 900, 300}, false, {}}});
}

// Property: a tilted pose (rx, ry non-zero) reproduces its two §5 points to 1e-3 px.
TEST(WorkedExamples, TiltedPose) {
  expectExamples(
      pose(1430.26, 1052.05, 512.35, 0.5, -0.3, 33.0),
      {{{0, 0, 400}, true, {280.5421, 277.6284}}, {{3000, 500, 450}, true, {474.3165, 178.9972}}});
}

// Property: exact back-projection of pixel (500, 300) gives the §5 mirror point and direction.
TEST(WorkedExamples, BackProjection) {
  const SensorModel<double> model(test::paperSensor());
  Ray<double> ray;
  ASSERT_TRUE(backProject(model, PoseTransform<double>(pose(1000, 900, 513, 0, 0, 106)),
                          Vec2<double>(500, 300), &ray));
  EXPECT_NEAR(ray.origin.x(), 989.6537, 1e-4);
  EXPECT_NEAR(ray.origin.y(), 922.5127, 1e-4);
  EXPECT_NEAR(ray.origin.z(), 533.6470, 1e-4);
  EXPECT_NEAR(ray.dir.x(), -0.4159, 1e-4);
  EXPECT_NEAR(ray.dir.y(), 0.9063, 1e-4);
  EXPECT_NEAR(ray.dir.z(), -0.0749, 1e-4);
  EXPECT_NEAR(ray.dir.norm(), 1.0, 1e-12);
}

// Property: the float instantiation agrees with double to well under a pixel on §5 points.
TEST(WorkedExamples, FloatMatchesDouble) {
  const SensorModel<double> md(test::paperSensor());
  const SensorModel<float> mf(test::paperSensor().cast<float>());
  const Pose<double> p = pose(1000, 900, 513, 0, 0, 106);
  Vec2<double> pd;
  Vec2<float> pf;
  ASSERT_EQ(projectVirtual(md, PoseTransform<double>(p), Vec3<double>(2000, 900, 513), &pd),
            Visibility::kSeen);
  ASSERT_EQ(
      projectVirtual(mf, PoseTransform<float>(p.cast<float>()), Vec3<float>(2000, 900, 513), &pf),
      Visibility::kSeen);
  EXPECT_LT((pf.cast<double>() - pd).norm(), 2e-3);
}

}  // namespace
}  // namespace syclop
