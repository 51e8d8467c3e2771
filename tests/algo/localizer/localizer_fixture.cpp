// The paper-lab set-up for localization tests.
#include "localizer_fixture.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop::test {

const PaperLab& paperLab() {
  static const PaperLab lab = [] {
    PaperLab l;
    auto s = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
    auto lm = loadLandmarks(SYCLOP_SOURCE_DIR "/board/maps/paper-lab/landmarks.csv");
    if (!s || !lm) {
      ADD_FAILURE() << "cannot load the paper-lab set-up";
      return l;
    }
    l.sensor = *s;
    l.landmarks = *lm;
    l.grid = gridForLandmarks(l.landmarks);
    l.entries.resize(l.grid.entryCount());
    buildBaseEntries(SensorModel<double>(l.sensor), l.landmarks, l.grid, 0, l.entries.size(),
                     l.entries.data());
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

double planarErrorMm(const Pose<double>& a, const Pose<double>& truth) {
  return std::hypot(a.t.x() - truth.t.x(), a.t.y() - truth.t.y());
}

double rzErrorDeg(const Pose<double>& a, const Pose<double>& truth) {
  return std::abs(std::remainder(radToDeg(a.r.z() - truth.r.z()), 360.0));
}

}  // namespace syclop::test
