// Survey scenarios: frames of the trajectory scene's floor with the exact projections of its
// landmarks (noise and clutter added), and a map measured with a tape.
#pragma once

#include <algorithm>
#include <random>
#include <vector>

#include "../model_fixtures.hpp"
#include "syclop/algo/calibration/survey.hpp"
#include "trajectory_scene.hpp"

namespace syclop::test {

inline const SensorModel<double> kPaperModel{paperSensor()};

inline std::vector<Landmark> trueLandmarks() {
  std::vector<Landmark> out;
  const auto points = sceneLandmarks();
  for (int i = 0; i < kSceneLandmarks; ++i) out.push_back({i + 1, points[size_t(i)]});
  return out;
}

// A pose over the scene's central floor, where every landmark is seen: x 600..2000,
// y 500..1500 mm, height 505..518 mm, |rx|, |ry| <= 1 degree, any rz.
inline Pose<double> floorPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> x(600, 2000), y(500, 1500), z(505, 518), tilt(-1, 1),
      turn(0, 360);
  Pose<double> p;
  p.t << x(rng), y(rng), z(rng);
  p.r << degToRad(tilt(rng)), degToRad(tilt(rng)), degToRad(turn(rng));
  return p;
}

struct Scenario {
  std::vector<Landmark> truth;
  std::vector<Landmark> measured;  // as the map has them
  std::vector<bool> fixed;
  std::vector<SurveyFrame> frames;
  std::vector<Pose<double>> poses;  // the truth
  std::vector<int> framesSeeing;    // per landmark
};

// `frames` frames: the exact projections of the true landmarks with Gaussian noise noisePx per
// coordinate, plus `clutter` random points of the disc; each frame's start pose off the truth by
// up to startMm and startDeg. Landmarks other than fixedIds measured up to errorMm off along
// every axis.
inline Scenario makeScenario(std::uint32_t seed, int frames, double noisePx, int clutter,
                             double errorMm, double startMm, double startDeg,
                             std::vector<int> fixedIds = {1, 5, 9}) {
  std::mt19937 rng(seed);
  Scenario s;
  s.truth = trueLandmarks();
  s.measured = s.truth;
  s.fixed.assign(s.truth.size(), false);
  s.framesSeeing.assign(s.truth.size(), 0);
  std::uniform_real_distribution<double> error(-errorMm, errorMm);
  for (size_t l = 0; l < s.truth.size(); ++l) {
    s.fixed[l] = std::find(fixedIds.begin(), fixedIds.end(), s.truth[l].id) != fixedIds.end();
    if (s.fixed[l]) continue;
    s.measured[l].position += Vec3<double>(error(rng), error(rng), error(rng));
  }
  std::normal_distribution<double> noise(0, noisePx > 0 ? noisePx : 1);
  std::uniform_real_distribution<double> u(150, 620), v(60, 520), offMm(-startMm, startMm),
      offDeg(-startDeg, startDeg);
  for (int f = 0; f < frames; ++f) {
    const Pose<double> pose = floorPose(rng);
    const PoseTransform<double> tf(pose);
    SurveyFrame frame;
    for (size_t l = 0; l < s.truth.size(); ++l) {
      Vec2<double> px;
      if (projectExact(kPaperModel, tf, s.truth[l].position, &px) != Visibility::kSeen) continue;
      ++s.framesSeeing[l];
      if (noisePx > 0) px += Vec2<double>(noise(rng), noise(rng));
      frame.points.push_back({float(px.x()), float(px.y()), 1000});
    }
    for (int c = 0; c < clutter; ++c) frame.points.push_back({float(u(rng)), float(v(rng)), 500});
    frame.initialPose = pose;
    frame.initialPose.t += Vec3<double>(offMm(rng), offMm(rng), 0);
    frame.initialPose.r.z() += degToRad(offDeg(rng));
    s.frames.push_back(frame);
    s.poses.push_back(pose);
  }
  return s;
}

}  // namespace syclop::test
