// Shared inputs of the calibration tests.
#include "calib_fixture.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "syclop/formats/map_file.hpp"
#include "syclop/formats/pattern_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop::test {

const SensorParams<double>& nominalSensor() {
  static const SensorParams<double> s = [] {
    auto r = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
    if (!r) ADD_FAILURE() << r.error().message;
    return r ? *r : SensorParams<double>{};
  }();
  return s;
}

const SensorParams<double>& trueSensor() {
  static const SensorParams<double> s = [] {
    SensorParams<double> t = nominalSensor();
    t.au *= 1.018;
    t.av *= 0.983;
    t.u0 += 4.5;
    t.v0 -= 4.0;
    t.k1 *= 1.45;
    t.crx += degToRad(0.45);
    t.cry -= degToRad(0.45);
    t.ct += Vec3<double>(1.9, -1.8, 4.6);
    return t;
  }();
  return s;
}

const CalibrationPattern& boxPattern() {
  static const CalibrationPattern p = [] {
    auto r = loadPatternFile(SYCLOP_SOURCE_DIR "/board/maps/calib-box/pattern.toml");
    if (!r) ADD_FAILURE() << r.error().message;
    return r ? *r : CalibrationPattern{};
  }();
  return p;
}

const std::array<Pose<double>, kCalibImages>& boxPoses() {
  static const std::array<Pose<double>, kCalibImages> poses = [] {
    // x y z (mm), rx ry rz (degrees).
    const double v[kCalibImages][6] = {{1.5, -2, 1, 1.5, -1, 3},
                                       {-2.5, 1, -2, -2, 0.5, -4},
                                       {0.5, 2.5, 2, 0.5, 2, 8},
                                       {2, 0.5, -1, -1, -2, -6},
                                       {-1, -1.5, 0.5, 2.5, 1.5, 1}};
    std::array<Pose<double>, kCalibImages> p;
    for (int k = 0; k < kCalibImages; ++k) {
      p[size_t(k)].t << v[k][0], v[k][1], v[k][2];
      p[size_t(k)].r << degToRad(v[k][3]), degToRad(v[k][4]), degToRad(v[k][5]);
    }
    return p;
  }();
  return poses;
}

const Bvh& boxScene() {
  static const std::unique_ptr<Bvh> bvh = [] {
    auto map = loadMap(SYCLOP_SOURCE_DIR "/board/maps/calib-box");
    if (!map) {
      ADD_FAILURE() << map.error().message;
      return std::make_unique<Bvh>();
    }
    return std::make_unique<Bvh>(map->scene);
  }();
  return *bvh;
}

Image renderBox(const SensorParams<double>& sensor, const Pose<double>& pose, int seed) {
  RenderOptions o;
  o.supersample = 4;
  o.blurSigma = 0.7;
  o.noiseSigma = 2;
  o.seed = std::uint64_t(seed);
  o.threads = 2;
  return Renderer(sensor, boxScene()).render(pose, o);
}

const Image& trueImage(int k) {
  static std::array<std::unique_ptr<Image>, kCalibImages> images;
  std::unique_ptr<Image>& img = images[size_t(k)];
  if (!img) img = std::make_unique<Image>(renderBox(trueSensor(), boxPoses()[size_t(k)], 100 + k));
  return *img;
}

std::vector<Image> trueImages() {
  std::vector<Image> v;
  for (int k = 0; k < kCalibImages; ++k) v.push_back(trueImage(k));
  return v;
}

std::vector<CalibrationImage> detectAll(const PatternDetector& detector,
                                        const std::vector<Image>& images) {
  std::vector<CalibrationImage> out;
  for (const Image& img : images) {
    const PatternDetection d = detector.detect(img.view());
    EXPECT_TRUE(d.found) << d.failure;
    CalibrationImage ci;
    ci.points = d.points;
    ci.initialPose.r.z() = d.yaw;
    out.push_back(std::move(ci));
  }
  return out;
}

}  // namespace syclop::test
