// The renderer's physics, measured on synthetic scenes: the rim's image, point targets against
// the exact and the virtual-point projections, the accuracy of interpolated sample rays,
// determinism across thread counts, and the camera effects.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop {
namespace {

const Pose<double> kIdentity{};

void addQuad(Scene& s, const Vec3<double>& a, const Vec3<double>& b, const Vec3<double>& c,
             const Vec3<double>& d, std::uint32_t material) {
  const auto base = std::uint32_t(s.vertices.size());
  for (const Vec3<double>& p : {a, b, c, d}) s.vertices.push_back(p);
  s.triangles.push_back({{base, base + 1, base + 2}, material});
  s.triangles.push_back({{base, base + 2, base + 3}, material});
}

// A closed white box, 10 m wide, around the origin: every reflected ray sees white.
Scene whiteRoom() {
  Scene s;
  s.materials.push_back({"white", 1.0f});
  const double h = 5000;
  const Vec3<double> c[8] = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                             {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
  const int faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                           {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (const auto& f : faces) addQuad(s, c[f[0]], c[f[1]], c[f[2]], c[f[3]], 0);
  return s;
}

SensorParams<double> offAxisSensor() {
  SensorParams<double> p;
  // camera centre about 3.5 mm off the cone axis
  p.ct.x() += 3.0;
  p.ct.y() -= 1.8;
  return p;
}

// Property: the rim of the mirror images as the camera's view of the rim circle (R, H): along
// 720 directions the white-to-black edge lies within 1 px of the projected rim (measured: under
// 0.1 px), and the circle's radius is the predicted one, about 265 px.
TEST(Renderer, RimImagesAsThePredictedCircle) {
  const Scene scene = whiteRoom();
  const Bvh bvh(scene);
  const SensorParams<double> sp;
  const SensorModel<double> m(sp);
  const Renderer renderer(sp, bvh);
  RenderOptions o;
  o.threads = 2;
  const GreyImage img = renderer.trace(kIdentity, o);

  constexpr int kDirections = 720;
  std::vector<Vec2<double>> rim;
  Vec2<double> centre = Vec2<double>::Zero();
  for (int k = 0; k < kDirections; ++k) {
    const double phi = 2 * kPi<double> * k / kDirections;
    Vec2<double> px;
    ASSERT_TRUE(projectPinhole(
        sp, m.coneToCamera(Vec3<double>(72 * std::cos(phi), 72 * std::sin(phi), 60)), &px));
    rim.push_back(px);
    centre += px / kDirections;
  }
  const auto bilinear = [&](const Vec2<double>& p) {
    const int i = int(std::floor(p.x()));
    const int j = int(std::floor(p.y()));
    const double fx = p.x() - i;
    const double fy = p.y() - j;
    return (1 - fy) * ((1 - fx) * img.at(i, j) + fx * img.at(i + 1, j)) +
           fy * ((1 - fx) * img.at(i, j + 1) + fx * img.at(i + 1, j + 1));
  };
  double worst = 0;
  double predicted = 0;
  double measured = 0;
  for (const Vec2<double>& p : rim) {
    const Vec2<double> dir = (p - centre).normalized();
    const double r0 = (p - centre).norm();
    // Walk outwards to where the profile crosses half of white.
    double edge = -1;
    for (double r = r0 - 6; r < r0 + 6; r += 0.01) {
      const double a = bilinear(centre + r * dir);
      const double b = bilinear(centre + (r + 0.01) * dir);
      if (a >= 127.5 && b < 127.5) {
        edge = r + 0.01 * (a - 127.5) / (a - b);
        break;
      }
    }
    ASSERT_GT(edge, 0) << "no edge towards " << p.transpose();
    worst = std::max(worst, std::abs(edge - r0));
    predicted += r0 / kDirections;
    measured += edge / kDirections;
  }
  std::printf("rim: predicted radius %.3f px, measured %.3f px, worst gap %.3f px\n", predicted,
              measured, worst);
  EXPECT_NEAR(predicted, 265, 5);
  EXPECT_NEAR(measured, predicted, 1.0);
  EXPECT_LT(worst, 1.0);
}

// Small bright discs, about 4 px across in the image, at 1.5 m along the rays of chosen pixels,
// facing the sensor; nothing else in the scene. Each disc is an ellipse in its plane, stretched
// along the horizontal so that both image directions (about 1030 px per radian radially, r px
// per radian tangentially at r px from the centre) see it the same size.
struct Targets {
  Scene scene;
  std::vector<std::vector<Vec3<double>>> outlines;  // world (= cone) frame, pose identity
};

constexpr int kOutline = 96;

Targets pointTargets(const SensorModel<double>& m) {
  Targets t;
  t.scene.materials.push_back({"white", 1.0f});
  const Vec2<double> c(m.params().u0, m.params().v0);
  const double radii[] = {30, 60, 110, 170, 230, 250};
  for (int k = 0; k < 6; ++k) {
    const double a = 0.4 + 2 * kPi<double> * k / 6;
    const Vec2<double> px = c + radii[k] * Vec2<double>(std::cos(a), std::sin(a));
    Ray<double> ray;
    EXPECT_TRUE(backProjectCone(m, px, &ray));
    const double dist = 1500;
    const Vec3<double> p = ray.origin + dist * ray.dir;
    const Vec3<double> across = Vec3<double>::UnitZ().cross(ray.dir).normalized();
    const Vec3<double> up = ray.dir.cross(across);
    // about 2 px each
    const double ra = 2 * dist / radii[k];
    const double ru = 2 * dist / 1030.0;
    std::vector<Vec3<double>> outline;
    for (int q = 0; q < kOutline; ++q) {
      const double th = 2 * kPi<double> * q / kOutline + 0.1;
      outline.push_back(p + ra * std::cos(th) * across + ru * std::sin(th) * up);
    }
    const auto base = std::uint32_t(t.scene.vertices.size());
    t.scene.vertices.push_back(p);
    for (const Vec3<double>& v : outline) t.scene.vertices.push_back(v);
    for (int q = 0; q < kOutline; ++q)
      t.scene.triangles.push_back(
          {{base, base + 1 + std::uint32_t(q), base + 1 + std::uint32_t((q + 1) % kOutline)}, 0});
    t.outlines.push_back(outline);
  }
  return t;
}

// What a model predicts for a target: the area centroid of its projected outline (the disc's
// image is not exactly an ellipse centred on the image of its centre; near the apex the
// difference reaches 0.07 px).
Vec2<double> predictedCentroid(const SensorModel<double>& m, ReflectionModel model,
                               const std::vector<Vec3<double>>& outline) {
  const PoseTransform<double> pose(kIdentity);
  std::vector<Vec2<double>> q;
  for (const Vec3<double>& p : outline) {
    Vec2<double> px;
    const Visibility v = model == ReflectionModel::kExact ? projectExact(m, pose, p, &px)
                                                          : projectVirtual(m, pose, p, &px);
    EXPECT_EQ(v, Visibility::kSeen);
    q.push_back(px);
  }
  double area = 0;
  Vec2<double> c = Vec2<double>::Zero();
  for (size_t k = 0; k < q.size(); ++k) {
    const Vec2<double>& a = q[k];
    const Vec2<double>& b = q[(k + 1) % q.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross;
    c += (a + b) * cross;
  }
  return c / (3 * area);
}

Vec2<double> centroid(const GreyImage& img, const Vec2<double>& near) {
  double s = 0;
  double su = 0;
  double sv = 0;
  const int i0 = int(std::lround(near.x()));
  const int j0 = int(std::lround(near.y()));
  for (int j = j0 - 8; j <= j0 + 8; ++j)
    for (int i = i0 - 8; i <= i0 + 8; ++i)
      s += img.at(i, j), su += i * img.at(i, j), sv += j * img.at(i, j);
  return {su / s, sv / s};
}

struct TargetErrors {
  double own = 0;               // centroid to the rendering model's own prediction, worst
  double virtualBeyondGap = 0;  // exact render: |centroid - virtual| - |virtual - exact|, worst
  double gap = 0;               // |virtual - exact| predictions, worst
};

// Renders the targets and compares each centroid with the exact and virtual-point predictions.
TargetErrors measureTargets(const SensorParams<double>& sp, ReflectionModel model,
                            bool exactSamples, std::vector<Vec2<double>>* centroids = nullptr) {
  const SensorModel<double> m(sp);
  const Targets t = pointTargets(m);
  const Bvh bvh(t.scene);
  const Renderer renderer(sp, bvh);
  TargetErrors e;
  for (const auto& outline : t.outlines) {
    const Vec2<double> exact = predictedCentroid(m, ReflectionModel::kExact, outline);
    const Vec2<double> virt = predictedCentroid(m, ReflectionModel::kVirtualPoint, outline);
    const Vec2<double>& own = model == ReflectionModel::kExact ? exact : virt;
    // Only the pixels around the target: a window does not change the pixels it keeps.
    RenderOptions o;
    o.supersample = 8;
    o.model = model;
    o.exactSamples = exactSamples;
    const int i = int(std::lround(own.x()));
    const int j = int(std::lround(own.y()));
    o.window = {i - 10, j - 10, i + 10, j + 10};
    const GreyImage img = renderer.trace(kIdentity, o);
    const Vec2<double> c = centroid(img, own);
    if (centroids) centroids->push_back(c);
    const double gap = (virt - exact).norm();
    e.own = std::max(e.own, (c - own).norm());
    e.gap = std::max(e.gap, gap);
    if (model == ReflectionModel::kExact)
      e.virtualBeyondGap = std::max(e.virtualBeyondGap, (c - virt).norm() - gap);
  }
  return e;
}

// Property: a point-like target renders where the exact forward projection puts it (centroid
// within 0.05 px), and as far from the virtual-point prediction as the two models differ there,
// for the paper's sensor (gap up to about 0.5 px) and one 3.5 mm off the axis (several px).
TEST(Renderer, PointTargetsRenderAtTheirExactProjection) {
  for (const SensorParams<double>& sp : {SensorParams<double>{}, offAxisSensor()}) {
    const TargetErrors e = measureTargets(sp, ReflectionModel::kExact, false);
    std::printf(
        "exact render: centroid to exact projection %.4f px; models' gap up to %.3f px; "
        "centroid to virtual beyond the gap %.4f px\n",
        e.own, e.gap, e.virtualBeyondGap);
    EXPECT_LT(e.own, 0.05);
    EXPECT_LT(e.virtualBeyondGap, 0.05);
  }
}

// Property: --virtual renders each target at its virtual-point projection, within 0.05 px.
TEST(Renderer, VirtualPointModeMatchesTheVirtualProjection) {
  for (const SensorParams<double>& sp : {SensorParams<double>{}, offAxisSensor()}) {
    const TargetErrors e = measureTargets(sp, ReflectionModel::kVirtualPoint, false);
    std::printf("virtual render: centroid to virtual projection %.4f px (gap %.3f px)\n", e.own,
                e.gap);
    EXPECT_LT(e.own, 0.05);
  }
}

// Property: a sample ray interpolated from its pixel's corners leads, 1.5 m out, to a point
// whose exact projection is within 0.005 px of the sample, everywhere on the mirror (samples
// every 1.37 px), for the paper's sensor and one 3.5 mm off the axis.
TEST(Renderer, InterpolatedSampleRaysAgreeWithExactOnes) {
  const Bvh bvh(Scene{});
  for (const SensorParams<double>& sp : {SensorParams<double>{}, offAxisSensor()}) {
    const Renderer renderer(sp, bvh);
    const SensorModel<double>& m = renderer.model();
    double worst = 0;
    double worstRadius = 0;
    int n = 0;
    for (double v = 0.3; v < sp.height; v += 1.37)
      for (double u = 0.3; u < sp.width; u += 1.37) {
        Ray<double> r;
        if (!renderer.sampleRay(Vec2<double>(u, v), false, &r)) continue;
        Vec2<double> back;
        ASSERT_EQ(projectExactCone(m, Vec3<double>(r.origin + 1500 * r.dir), &back),
                  Visibility::kSeen);
        const double e = (back - Vec2<double>(u, v)).norm();
        if (e > worst) worst = e, worstRadius = std::hypot(u - sp.u0, v - sp.v0);
        ++n;
      }
    std::printf(
        "interpolated sample rays: worst %.5f px (at %.0f px from the centre), %d samples\n", worst,
        worstRadius, n);
    EXPECT_GT(n, 100000);
    EXPECT_LT(worst, 0.005);
  }
}

// A cluttered room: random grey quads around the sensor.
Scene clutter() {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> pos(-3000, 3000), z(-800, 800), size(50, 400);
  Scene s = whiteRoom();
  s.materials[0].albedo = 0.5f;
  for (int k = 0; k < 10; ++k) s.materials.push_back({std::to_string(k), 0.1f * k});
  for (int k = 0; k < 500; ++k) {
    const Vec3<double> c(pos(rng), pos(rng), z(rng));
    const double a = size(rng);
    const double b = size(rng);
    addQuad(s, c, c + Vec3<double>(a, 0, 0), c + Vec3<double>(a, b, b), c + Vec3<double>(0, b, b),
            std::uint32_t(1 + k % 10));
  }
  return s;
}

// The clutter seen by the default sensor from a pose slightly tilted.
struct ClutterView {
  const Scene scene = clutter();
  const Bvh bvh{scene};
  const Renderer renderer{SensorParams<double>{}, bvh};
  const Pose<double> pose{Vec3<double>(100, -50, 20), Vec3<double>(0.01, -0.02, 1.0)};
};

// Property: the same scene, pose and options give byte-identical frames on 1, 2, 3 and 8
// threads (3 for the virtual-point model), on a band of 140 rows across the mirror; the noise
// follows its seed.
TEST(Renderer, FramesDoNotDependOnTheThreadCount) {
  const ClutterView view;
  const Renderer& renderer = view.renderer;
  const Pose<double>& pose = view.pose;
  const auto same = [](const Image& a, const Image& b) {
    return std::equal(a.data(), a.data() + size_t(a.width()) * size_t(a.height()), b.data());
  };
  for (ReflectionModel model : {ReflectionModel::kExact, ReflectionModel::kVirtualPoint}) {
    RenderOptions o;
    o.supersample = 2;
    o.blurSigma = 0.7;
    o.noiseSigma = 2;
    o.seed = 9;
    o.vignetting = 0.5;
    o.model = model;
    o.window = {0, 180, 767, 319};
    o.threads = 1;
    const Image ref = renderer.render(pose, o);
    for (int threads : {2, 3, 8}) {
      if (model == ReflectionModel::kVirtualPoint && threads != 3) continue;  // the slow one
      o.threads = threads;
      EXPECT_TRUE(same(ref, renderer.render(pose, o))) << threads << " threads";
    }
    o.seed = 10;
    EXPECT_FALSE(same(ref, renderer.render(pose, o)));
  }
}

// Property: the added noise has the requested sigma (plus quantisation's 1/12 variance) and zero
// mean; blur keeps the mean; vignetting is 1 at the principal point and cos^4 off it.
TEST(Renderer, CameraEffectsDoWhatTheySay) {
  const Bvh bvh(Scene{});
  const SensorParams<double> sp;
  const Renderer renderer(sp, bvh);
  GreyImage flat{sp.width, sp.height, std::vector<float>(size_t(sp.width) * sp.height, 100.0f)};
  RenderOptions o;
  o.noiseSigma = 2;
  o.seed = 3;
  const Image noisy = renderer.finish(flat, o);
  double s = 0;
  double s2 = 0;
  const size_t n = size_t(sp.width) * sp.height;
  for (size_t k = 0; k < n; ++k)
    s += noisy.data()[k], s2 += double(noisy.data()[k]) * noisy.data()[k];
  const double mean = s / n;
  const double sd = std::sqrt(s2 / n - mean * mean);
  std::printf("noise: mean %.4f, sd %.4f (expected %.4f)\n", mean, sd, std::sqrt(4 + 1.0 / 12));
  EXPECT_NEAR(mean, 100, 0.02);
  EXPECT_NEAR(sd, std::sqrt(4 + 1.0 / 12), 0.02);

  GreyImage edge = flat;
  for (int j = 0; j < sp.height; ++j)
    for (int i = sp.width / 2; i < sp.width; ++i) edge.pixels[size_t(j) * sp.width + i] = 200;
  o = RenderOptions{};
  o.blurSigma = 1.5;
  const Image blurred = renderer.finish(edge, o);
  double before = 0;
  double after = 0;
  for (size_t k = 0; k < n; ++k) before += edge.pixels[k], after += blurred.data()[k];
  EXPECT_NEAR(after / n, before / n, 0.01);
  EXPECT_GT(blurred.at(sp.width / 2 - 1, 100), 110);
  EXPECT_LT(blurred.at(sp.width / 2, 100), 190);

  o = RenderOptions{};
  o.vignetting = 1;
  GreyImage bright = flat;
  for (float& v : bright.pixels) v = 200;
  const Image vig = renderer.finish(bright, o);
  EXPECT_EQ(vig.at(384, 288), 200);
  Vec3<double> ray;
  ASSERT_TRUE(unprojectPinhole(sp, Vec2<double>(0, 0), &ray));
  const double cos2 = 1 / ray.squaredNorm();
  EXPECT_NEAR(vig.at(0, 0), 200 * cos2 * cos2, 0.5);
}

// Property: out-of-range or non-finite options are refused, naming the option and its range.
TEST(Renderer, OptionsAreValidated) {
  const auto error = [](void (*change)(RenderOptions&)) {
    RenderOptions o;
    change(o);
    const auto e = validateRenderOptions(o);
    return e ? std::string(e->option) + ": " + e->reason : std::string("(accepted)");
  };
  EXPECT_EQ(error([](RenderOptions&) {}), "(accepted)");
  EXPECT_EQ(error([](RenderOptions& o) { o.supersample = 0; }), "--supersample: must be 1..16");
  EXPECT_EQ(error([](RenderOptions& o) { o.supersample = 17; }), "--supersample: must be 1..16");
  EXPECT_EQ(error([](RenderOptions& o) { o.blurSigma = -1; }), "--blur: must be 0..10 pixels");
  EXPECT_EQ(error([](RenderOptions& o) { o.noiseSigma = NAN; }),
            "--noise: must be 0..100 grey levels");
  EXPECT_EQ(error([](RenderOptions& o) { o.vignetting = 2; }), "--vignetting: must be 0..1");
  EXPECT_EQ(error([](RenderOptions& o) { o.threads = 0; }), "--threads: must be 1..256");
  // The camera and motion options, each out of its range or not finite, then all at a limit.
  EXPECT_EQ(error([](RenderOptions& o) { o.gain = 0.005; }), "--gain: must be 0.01..10");
  EXPECT_EQ(error([](RenderOptions& o) { o.gain = 11; }), "--gain: must be 0.01..10");
  EXPECT_EQ(error([](RenderOptions& o) { o.gain = INFINITY; }), "--gain: must be 0.01..10");
  EXPECT_EQ(error([](RenderOptions& o) { o.shotNoise = 0.05; }),
            "--shot-noise: must be 0 (none) or 0.1..10000 electrons per grey level");
  EXPECT_EQ(error([](RenderOptions& o) { o.shotNoise = NAN; }),
            "--shot-noise: must be 0 (none) or 0.1..10000 electrons per grey level");
  EXPECT_EQ(error([](RenderOptions& o) { o.blackLevel = -1; }),
            "--black-level: must be 0..100 grey levels");
  EXPECT_EQ(error([](RenderOptions& o) { o.whiteLevel = 256; }),
            "--white-level: must be 1..255 grey levels");
  EXPECT_EQ(error([](RenderOptions& o) { o.gamma = 0.1; }), "--gamma: must be 0.2..5");
  EXPECT_EQ(error([](RenderOptions& o) { o.gamma = NAN; }), "--gamma: must be 0.2..5");
  EXPECT_EQ(error([](RenderOptions& o) { o.vignettingRim = 0.01; }),
            "--vignetting-rim: must be 0.05..1");
  EXPECT_EQ(error([](RenderOptions& o) { o.vignettingRim = 0.5, o.vignetting = 0.5; }),
            "--vignetting-rim: give --vignetting or --vignetting-rim, not both");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.velocity.y() = 6000; }),
            "--velocity: each component must be -5000..5000 mm/s");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.velocity.x() = NAN; }),
            "--velocity: each component must be -5000..5000 mm/s");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.angularVelocity.z() = degToRad(721.0); }),
            "--angular-velocity: each component must be -720..720 deg/s");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.exposureMs = 101; }),
            "--exposure: must be 0..100 ms");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.exposureMs = -1; }),
            "--exposure: must be 0..100 ms");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.subposes = 0; }), "--subposes: must be 1..32");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.subposes = 33; }), "--subposes: must be 1..32");
  EXPECT_EQ(error([](RenderOptions& o) { o.motion.fieldPeriodMs = 0.5; }),
            "--field-period: must be 1..100 ms");
  EXPECT_EQ(error([](RenderOptions& o) {
              o.gain = 10;
              o.shotNoise = 0.1;
              o.blackLevel = 100;
              o.whiteLevel = 1;
              o.gamma = 5;
              o.motion.velocity = Vec3<double>(-5000, 5000, 0);
              o.motion.subposes = 32;
              o.motion.exposureMs = 100;
              o.motion.fieldPeriodMs = 100;
              o.vignettingRim = 0.05;
            }),
            "(accepted)");
}

// Property: the pose at time t moves by t v and turns by t w (world frame) from the given
// pose, which is the pose at t = 0; anglesXYZ inverts rotationXYZ.
TEST(Motion, PoseAtMovesAndTurnsLinearlyInTime) {
  const Pose<double> pose{Vec3<double>(1200, 900, 511.5), Vec3<double>(0.01, -0.02, 0.5)};
  MotionOptions m;
  m.velocity = Vec3<double>(600, -100, 0);
  m.angularVelocity = Vec3<double>(0, 0, degToRad(40.0));
  const Pose<double> p0 = Renderer::poseAt(pose, m, 0);
  EXPECT_EQ(p0.t, pose.t);
  EXPECT_EQ(p0.r, pose.r);
  const Pose<double> p = Renderer::poseAt(pose, m, 10);
  EXPECT_NEAR((p.t - pose.t - Vec3<double>(6, -1, 0)).norm(), 0, 1e-12);
  const Mat3<double> turned = rotZ(degToRad(0.4)) * rotationXYZ(0.01, -0.02, 0.5);
  EXPECT_NEAR((rotationXYZ(p.r.x(), p.r.y(), p.r.z()) - turned).norm(), 0, 1e-12);
  const Vec3<double> angles(-0.3, 0.2, 2.5);
  EXPECT_NEAR((anglesXYZ(rotationXYZ(angles.x(), angles.y(), angles.z())) - angles).norm(), 0,
              1e-12);
}

RenderOptions motionWindow() {
  RenderOptions o;
  o.supersample = 2;
  o.window = {200, 150, 599, 219};  // 400 x 70 px across the mirror
  o.threads = 2;
  o.motion.velocity = Vec3<double>(600, 0, 0);
  o.motion.angularVelocity = Vec3<double>(0, 0, degToRad(40.0));
  o.motion.exposureMs = 20;
  o.motion.subposes = 4;
  return o;
}

double largestDifference(const GreyImage& a, const GreyImage& b) {
  double d = 0;
  for (size_t k = 0; k < a.pixels.size(); ++k)
    d = std::max(d, double(std::abs(a.pixels[k] - b.pixels[k])));
  return d;
}

// Property: a moving exposure is the mean of the traces at the sub-poses spread evenly over it,
// poseAt((k + 1/2) T / S - T / 2), k = 0..S-1 (0.6 m/s and 40 deg/s over 20 ms, 4 sub-poses);
// it differs from the still frame; with zero velocity, or a zero exposure, it is the still
// frame exactly.
TEST(Motion, ExposureIsTheMeanOfTheSubPoseTraces) {
  const ClutterView view;
  const Renderer& renderer = view.renderer;
  const Pose<double>& pose = view.pose;
  RenderOptions o = motionWindow();
  const GreyImage moving = renderer.expose(pose, o);
  GreyImage mean = renderer.trace(pose, o);
  std::fill(mean.pixels.begin(), mean.pixels.end(), 0.0f);
  for (double t : {-7.5, -2.5, 2.5, 7.5}) {
    const GreyImage sub = renderer.trace(Renderer::poseAt(pose, o.motion, t), o);
    for (size_t k = 0; k < mean.pixels.size(); ++k) mean.pixels[k] += sub.pixels[k] / 4;
  }
  EXPECT_LT(largestDifference(moving, mean), 1e-4);
  const GreyImage still = renderer.trace(pose, o);
  EXPECT_GT(largestDifference(moving, still), 20);  // edges smeared by several pixels

  o.motion.velocity.setZero();
  o.motion.angularVelocity.setZero();
  EXPECT_EQ(renderer.expose(pose, o).pixels, still.pixels);
  o = motionWindow();
  o.motion.exposureMs = 0;
  EXPECT_EQ(renderer.expose(pose, o).pixels, still.pixels);
}

// Property: an interlaced frame's even rows are the exposure at -P/2 and its odd rows the
// exposure at +P/2 (P = 20 ms, 0.5 m/s, instantaneous fields), row for row exactly.
TEST(Motion, InterlacedRowsComeFromTheTwoFieldPoses) {
  const ClutterView view;
  const Renderer& renderer = view.renderer;
  const Pose<double>& pose = view.pose;
  RenderOptions o = motionWindow();
  o.motion.velocity = Vec3<double>(500, 0, 0);
  o.motion.angularVelocity.setZero();
  o.motion.exposureMs = 0;
  o.motion.interlaced = true;
  const GreyImage frame = renderer.expose(pose, o);
  const GreyImage first = renderer.trace(Renderer::poseAt(pose, o.motion, -10), o);
  const GreyImage second = renderer.trace(Renderer::poseAt(pose, o.motion, 10), o);
  int differing = 0;
  for (int j = 0; j < frame.height; ++j)
    for (int i = 0; i < frame.width; ++i) {
      const GreyImage& field = j % 2 == 0 ? first : second;
      ASSERT_EQ(frame.at(i, j), field.at(i, j)) << i << ", " << j;
      differing += first.at(i, j) != second.at(i, j);
    }
  EXPECT_GT(differing, 1000);  // the fields do differ: the sensor moved 10 mm between them
}

// Property: vignettingRim sets the relative illumination at the rim's image: over 360 points
// of the projected rim a flat 200 becomes 0.45 x 200 on average (within 1 grey level).
TEST(Renderer, VignettingRimReachesItsIlluminationAtTheRim) {
  const Bvh bvh(Scene{});
  const SensorParams<double> sp;
  const Renderer renderer(sp, bvh);
  RenderOptions o;
  o.vignettingRim = 0.45;
  const Image img = renderer.finish(
      GreyImage{sp.width, sp.height, std::vector<float>(size_t(sp.width) * sp.height, 200.0f)}, o);
  double sum = 0;
  for (int k = 0; k < 360; ++k) {
    const double phi = degToRad(double(k));
    const Vec3<double> rim(sp.mirrorRadius * std::cos(phi), sp.mirrorRadius * std::sin(phi),
                           sp.mirrorHeight);
    Vec2<double> px;
    ASSERT_TRUE(projectPinhole(sp, renderer.model().coneToCamera(rim), &px));
    sum += img.at(int(std::lround(px.x())), int(std::lround(px.y())));
  }
  EXPECT_NEAR(sum / 360, 0.45 * 200, 1.0);
  EXPECT_EQ(img.at(384, 288), 200);  // 1 on the axis
}

}  // namespace
}  // namespace syclop
