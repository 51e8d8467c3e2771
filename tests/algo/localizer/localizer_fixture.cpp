// The paper-lab set-up for localization tests.
#include "localizer_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop::test {

const PaperLab& paperLab() {
  static const PaperLab lab = [] {
    PaperLab l;
    auto s = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
    auto map = loadMap(SYCLOP_SOURCE_DIR "/board/maps/paper-lab");
    if (!s || !map) {
      ADD_FAILURE() << "cannot load the paper-lab set-up";
      return l;
    }
    l.sensor = *s;
    l.landmarks = map->landmarks;
    const SensorModel<double> model(l.sensor);
    const BaseGrid grid = gridForLandmarks(l.landmarks);
    const Bvh bvh(map->scene);
    l.built = buildImageBase(model, l.landmarks, grid, cellsForGrid(grid), sceneSight(model, bvh),
                             floorTest(bvh, grid.z));
    return l;
  }();
  return lab;
}

std::vector<RecordedFrame> recordedFrames(const std::string& set) {
  std::vector<RecordedFrame> frames;
  auto truth = loadTruth(SYCLOP_SOURCE_DIR "/tests/data/frames/" + set);
  if (!truth) {
    ADD_FAILURE() << truth.error().message;
    return frames;
  }
  for (const TruthPose& t : *truth) {
    auto img = readImage(t.image);
    if (!img) {
      ADD_FAILURE() << img.error().message;
      continue;
    }
    frames.push_back({t, std::move(*img)});
  }
  return frames;
}

void addSpurious(std::vector<ImagePoint>* pts, int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> r(40, 250), a(0, 2 * kPi<double>);
  const size_t real = pts->size();
  while (int(pts->size() - real) < n) {
    const double rr = r(rng);
    const double aa = a(rng);
    const ImagePoint q{float(kPaperApexPx.x() + rr * std::cos(aa)),
                       float(kPaperApexPx.y() + rr * std::sin(aa)), 500};
    bool near = false;
    for (const ImagePoint& p : *pts) near |= std::hypot(p.u - q.u, p.v - q.v) < 8;
    if (!near) pts->push_back(q);
  }
}

double planarErrorMm(const Pose<double>& a, const Pose<double>& truth) {
  return std::hypot(a.t.x() - truth.t.x(), a.t.y() - truth.t.y());
}

double rzErrorDeg(const Pose<double>& a, const Pose<double>& truth) {
  return std::abs(std::remainder(radToDeg(a.r.z() - truth.r.z()), 360.0));
}

double angleErrorDeg(const Pose<double>& a, const Pose<double>& truth) {
  return std::max({radToDeg(std::abs(a.r.x() - truth.r.x())),
                   radToDeg(std::abs(a.r.y() - truth.r.y())), rzErrorDeg(a, truth)});
}

void Stats::add(const LocalizeResult& r, const Pose<double>& truth) {
  ++n;
  if (!r.valid) return;
  ++valid;
  const double e = planarErrorMm(r.pose, truth);
  maxPlanar = std::max(maxPlanar, e);
  sum2 += e * e;
  maxRz = std::max(maxRz, rzErrorDeg(r.pose, truth));
  maxZ = std::max(maxZ, std::abs(r.pose.t.z() - truth.t.z()));
  maxTilt = std::max({maxTilt, radToDeg(std::abs(r.pose.r.x() - truth.r.x())),
                      radToDeg(std::abs(r.pose.r.y() - truth.r.y()))});
}

double Stats::rms() const {
  return valid ? std::sqrt(sum2 / valid) : 0;
}

void Stats::print(const char* what) const {
  std::printf(
      "%s: %d/%d valid, max planar %.3f mm, RMS %.3f mm, max rz %.4f deg, max z %.3f mm, "
      "max rx/ry %.4f deg\n",
      what, valid, n, maxPlanar, rms(), maxRz, maxZ, maxTilt);
}

void expectWithin(const Stats& s, const Limits& l, const char* what) {
  EXPECT_LE(s.maxPlanar, l.maxPlanarMm) << what;
  EXPECT_LE(s.rms(), l.rmsMm) << what;
  EXPECT_LE(s.maxRz, l.maxRzDeg) << what;
  EXPECT_LE(s.maxZ, l.maxZMm) << what;
  EXPECT_LE(s.maxTilt, l.maxTiltDeg) << what;
}

}  // namespace syclop::test
