// Shared inputs of the calibration tests: the calibration box, the nominal sensor, a perturbed
// "true" sensor within the tolerances, five box poses, and their rendered images.
#pragma once

#include <array>
#include <vector>

#include "syclop/algo/calibration/calibrator.hpp"
#include "syclop/algo/core/image.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop::test {

inline constexpr int kCalibImages = 5;

// board/sensors/syclop-paper.toml: where calibration starts.
const SensorParams<double>& nominalSensor();

// The sensor the images are rendered with: the nominal one moved by realistic amounts (au +1.8 %,
// av -1.7 %, u0 +4.5 px, v0 -4 px, k1 +45 %, crx +0.45 deg, cry -0.45 deg, ctx +1.9 mm,
// cty -1.8 mm, ctz +4.6 mm), which puts its camera centre 3.5 mm off the cone axis.
const SensorParams<double>& trueSensor();

// board/maps/calib-box/pattern.toml.
const CalibrationPattern& boxPattern();

// The box poses of the five images (cone frame in the box frame): a few mm and degrees.
const std::array<Pose<double>, kCalibImages>& boxPoses();

// The calib-box scene's BVH, loaded once.
const Bvh& boxScene();

// The image of the box at `pose` seen by `sensor`: exact physics, 4 x 4 supersampling, blur
// 0.7 px, noise 2 grey levels with the given seed.
Image renderBox(const SensorParams<double>& sensor, const Pose<double>& pose, int seed);

// Box pose k seen by trueSensor(), noise seed 100 + k; each rendered once per process, when
// first asked for (about 0.7 s each).
const Image& trueImage(int k);
std::vector<Image> trueImages();

// Calibration images (points + initial pose from the mark) of trueImages().
std::vector<CalibrationImage> detectAll(const PatternDetector& detector,
                                        const std::vector<Image>& images);

}  // namespace syclop::test
