// The paper-lab set-up for localization tests: sensor, landmarks, a base built in memory, the
// recorded frames with their truth.
#pragma once

#include <memory>
#include <random>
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
  ImageBase built;  // with the scene's walls, as syclopd builds it without a base file
  ImageBaseView base() const { return built.view(); }
};

// Loaded once per process (the base takes a fraction of a second to build).
const PaperLab& paperLab();

// tests/data/frames/<set>/ with its truth.csv, images loaded.
std::vector<RecordedFrame> recordedFrames(const std::string& set);

// The paper's sensor's apex image (px).
inline const Vec2<double> kPaperApexPx(392.8, 283.6);

// Appends n clutter points (strength 500) inside the mirror disc of the paper's sensor, 40 to
// 250 px from its apex image, at least 8 px from every point already there.
void addSpurious(std::vector<ImagePoint>* pts, int n, std::mt19937& rng);

// Planar error (mm) and rz error (degrees, wrapped) of a pose against the truth.
double planarErrorMm(const Pose<double>& a, const Pose<double>& truth);
double rzErrorDeg(const Pose<double>& a, const Pose<double>& truth);
// The largest of the rx, ry and rz errors (degrees, rz wrapped).
double angleErrorDeg(const Pose<double>& a, const Pose<double>& truth);

// The errors of a run of results against their truths: the valid ones' worst planar, z, rz and
// rx/ry errors and planar RMS.
struct Stats {
  double maxPlanar = 0;  // mm
  double sum2 = 0;       // mm^2, of the planar errors
  double maxRz = 0;      // degrees
  double maxZ = 0;       // mm, against the truth's height
  double maxTilt = 0;    // degrees, the larger of rx and ry against the truth
  int n = 0;
  int valid = 0;
  void add(const LocalizeResult& r, const Pose<double>& truth);
  double rms() const;
  void print(const char* what) const;
};

// Regression limits, about twice what a test measures today (printed by Stats::print): a change
// that costs accuracy fails there long before it reaches the targets (dropping the
// exact-model final solve, for one, gives about 2.3 mm on Table 4).
struct Limits {
  double maxPlanarMm, rmsMm, maxRzDeg, maxZMm, maxTiltDeg;
};
void expectWithin(const Stats& s, const Limits& l, const char* what);

}  // namespace syclop::test
