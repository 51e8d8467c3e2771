// Camera files and profiles: the shipped files are the built-in profiles, keys set their
// options and nothing else, errors name file, line, key and value; and the dim profile makes
// paper-lab's targets as dim as issue 12 describes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim_fixtures.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/formats/camera_file.hpp"

namespace syclop {
namespace {

// Every option a camera can set, compared exactly.
void expectSameCamera(const RenderOptions& a, const RenderOptions& b, const std::string& what) {
  EXPECT_EQ(a.blurSigma, b.blurSigma) << what;
  EXPECT_EQ(a.vignetting, b.vignetting) << what;
  EXPECT_EQ(a.vignettingRim, b.vignettingRim) << what;
  EXPECT_EQ(a.gain, b.gain) << what;
  EXPECT_EQ(a.shotNoise, b.shotNoise) << what;
  EXPECT_EQ(a.noiseSigma, b.noiseSigma) << what;
  EXPECT_EQ(a.blackLevel, b.blackLevel) << what;
  EXPECT_EQ(a.whiteLevel, b.whiteLevel) << what;
  EXPECT_EQ(a.gamma, b.gamma) << what;
  EXPECT_EQ(a.motion.exposureMs, b.motion.exposureMs) << what;
  EXPECT_EQ(a.motion.subposes, b.motion.subposes) << what;
  EXPECT_EQ(a.motion.interlaced, b.motion.interlaced) << what;
  EXPECT_EQ(a.motion.fieldPeriodMs, b.motion.fieldPeriodMs) << what;
}

// Property: each built-in profile has its file board/cameras/NAME.toml with the same values,
// and the dim profile has issue 12's values.
TEST(CameraFile, ShippedFilesAreTheBuiltInProfiles) {
  const std::vector<std::string> names = cameraProfileNames();
  ASSERT_EQ(names, (std::vector<std::string>{"pal-ccd", "pal-ccd-dim"}));
  for (const std::string& name : names) {
    const auto builtIn = loadCamera(name);
    ASSERT_TRUE(builtIn) << builtIn.error().message;
    const auto file = loadCamera(SYCLOP_SOURCE_DIR "/board/cameras/" + name + ".toml");
    ASSERT_TRUE(file) << file.error().message;
    expectSameCamera(*builtIn, *file, name);
  }
  const RenderOptions dim = *loadCamera("pal-ccd-dim");
  EXPECT_EQ(dim.gain, 0.45);
  EXPECT_EQ(dim.blackLevel, 12);
  EXPECT_EQ(dim.vignettingRim, 0.45);
  EXPECT_EQ(dim.gamma, 1 / 2.2);
  EXPECT_EQ(dim.noiseSigma, 2.5);
  EXPECT_GT(dim.shotNoise, 0);
  EXPECT_FALSE(dim.motion.interlaced);
  EXPECT_TRUE(loadCamera("pal-ccd")->motion.interlaced);
}

// Property: a key sets its option only; options the file does not name keep the base's values,
// including those no camera file can set (supersampling, seed, motion's velocities).
TEST(CameraFile, KeysSetTheirOptionsAndNothingElse) {
  RenderOptions base;
  base.supersample = 3;
  base.seed = 42;
  base.noiseSigma = 1;
  base.motion.velocity = Vec3<double>(500, 0, 0);
  const auto o = parseCameraFile("gain = 2\nsubposes = 5\ninterlaced = true\n", "c.toml", base);
  ASSERT_TRUE(o) << o.error().message;
  RenderOptions expected = base;
  expected.gain = 2;
  expected.motion.subposes = 5;
  expected.motion.interlaced = true;
  expectSameCamera(*o, expected, "c.toml");
  EXPECT_EQ(o->supersample, 3);
  EXPECT_EQ(o->seed, 42u);
  EXPECT_EQ(o->motion.velocity, base.motion.velocity);
  const auto empty = parseCameraFile("# nothing\n", "e.toml");
  ASSERT_TRUE(empty);
  expectSameCamera(*empty, RenderOptions{}, "e.toml");
}

// Property: unknown keys, wrong types and out-of-range values are refused in one line naming
// the file, the line, the key and the value as written; so are unknown profiles.
TEST(CameraFile, ErrorsNameFileLineKeyAndValue) {
  const auto error = [](const std::string& text) {
    const auto o = parseCameraFile(text, "c.toml");
    return o ? std::string("(accepted)") : o.error().message;
  };
  EXPECT_EQ(error("gain = 0.5\ngian = 1\n"),
            "c.toml:2: key 'gian': unknown key (expected one of blur, vignetting, vignetting_rim, "
            "gain, shot_noise, noise, black_level, white_level, gamma, exposure, subposes, "
            "interlaced, field_period)");
  EXPECT_EQ(error("gain = 20\n"), "c.toml:1: key 'gain' = 20: must be 0.01..10");
  EXPECT_EQ(error("\ngamma = nan\n"), "c.toml:2: key 'gamma' = nan: must be 0.2..5");
  EXPECT_EQ(error("black_level = \"12\"\n"),
            "c.toml:1: key 'black_level' = \"12\": must be a number");
  EXPECT_EQ(error("subposes = 4.5\n"), "c.toml:1: key 'subposes' = 4.5: must be an integer");
  EXPECT_EQ(error("subposes = 99999999999\n"),
            "c.toml:1: key 'subposes' = 99999999999: must be 1..32");
  EXPECT_EQ(error("interlaced = 1\n"), "c.toml:1: key 'interlaced' = 1: must be true or false");
  EXPECT_EQ(error("exposure = 200\n"), "c.toml:1: key 'exposure' = 200: must be 0..100 ms");
  EXPECT_EQ(
      error("vignetting_rim = 0.5\nvignetting = 0.3\n"),
      "c.toml:1: key 'vignetting_rim' = 0.5: give --vignetting or --vignetting-rim, not both");
  EXPECT_EQ(error("[optics]\nblur = 1\n"),
            "c.toml:1: key 'optics': unknown key (expected one of blur, vignetting, "
            "vignetting_rim, gain, shot_noise, noise, black_level, white_level, gamma, exposure, "
            "subposes, interlaced, field_period)");
  const auto unknown = loadCamera("pal-cdd");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message,
            "--camera: no built-in profile 'pal-cdd' (profiles: pal-ccd, pal-ccd-dim; a camera "
            "file is named by a path with '/' or ending in .toml)");
  const auto missing = loadCamera("no-such-camera.toml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no-such-camera.toml"), std::string::npos);
}

// Property (issue 12): with the pal-ccd-dim profile, from (1200, 900, 511.5, 0, 0, 30 deg), each
// of paper-lab's twelve targets spans 60..100 grey levels between its black and its white (the
// 10th and 90th percentiles of the 15 x 15 px about its landmark's exact projection).
TEST(CameraFile, DimProfileGivesTheIssuesContrast) {
  const Map& map = test::committedMap("paper-lab");
  const SensorParams<double> sp = test::paperSensorFile();
  const Bvh bvh(map.scene);
  const Renderer renderer(sp, bvh);
  const Pose<double> pose{Vec3<double>(1200, 900, 511.5), Vec3<double>(0, 0, degToRad(30.0))};
  RenderOptions o = *loadCamera("pal-ccd-dim");
  o.threads = 2;
  o.seed = 1;
  const Image img = renderer.render(pose, o);
  const PoseTransform<double> transform(pose);
  for (const Landmark& l : map.landmarks) {
    Vec2<double> px;
    ASSERT_EQ(projectExact(renderer.model(), transform, l.position, &px), Visibility::kSeen);
    const int i0 = int(std::lround(px.x()));
    const int j0 = int(std::lround(px.y()));
    std::vector<int> v;
    for (int dj = -7; dj <= 7; ++dj)
      for (int di = -7; di <= 7; ++di) v.push_back(img.at(i0 + di, j0 + dj));
    std::sort(v.begin(), v.end());
    const int dark = v[v.size() / 10];
    const int bright = v[v.size() * 9 / 10];
    std::printf("landmark %2d at (%5.1f, %5.1f): %3d..%3d, contrast %d\n", l.id, px.x(), px.y(),
                dark, bright, bright - dark);
    EXPECT_GE(bright - dark, 60) << "landmark " << l.id;
    EXPECT_LE(bright - dark, 100) << "landmark " << l.id;
  }
}

}  // namespace
}  // namespace syclop
