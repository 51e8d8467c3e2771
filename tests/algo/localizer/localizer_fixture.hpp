// The paper-lab set-up for localization tests: sensor, landmarks, a base built in memory, the
// recorded frames with their truth.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "syclop/algo/localization/localizer.hpp"
#include "syclop/formats/truth_file.hpp"

namespace syclop::test {

struct RecordedFrame {
  TruthPose truth;
  Image image;
};

struct PaperLab {
  SensorParams<double> sensor;
  std::vector<Landmark> landmarks;
  BaseGrid grid;
  std::vector<BaseEntry16> entries;
  ImageBaseView base() const { return {grid, int(landmarks.size()), entries}; }
};

// Loaded once per process (the base takes a fraction of a second to build).
const PaperLab& paperLab();

// tests/data/frames/<set>/ with its truth.csv, images loaded.
std::vector<RecordedFrame> recordedFrames(const std::string& set);

// Planar error (mm) and rz error (degrees, wrapped) of a pose against the truth.
double planarErrorMm(const Pose<double>& a, const Pose<double>& truth);
double rzErrorDeg(const Pose<double>& a, const Pose<double>& truth);

}  // namespace syclop::test
