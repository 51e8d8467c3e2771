// Localization of the recorded degraded frames (tests/data/frames/degraded/, made by
// `syclop experiment robustness --save-frames`): a frame the method cannot solve must come out
// invalid with its reason, never as a wrong pose (issue 12).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "localizer_fixture.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop {
namespace {

using test::paperLab;

// degradations.csv: `frame,degradation,level`, one header line; frame -> "NAME:LEVEL".
std::map<int, std::string> loadDegradations(const std::string& path) {
  std::map<int, std::string> out;
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line) || line != "frame,degradation,level") {
    ADD_FAILURE() << path << ": missing or without its header";
    return out;
  }
  while (std::getline(in, line)) {
    const auto fields = splitFields(line, ',');
    if (fields.size() != 3) {
      ADD_FAILURE() << path << ": bad line '" << line << "'";
      continue;
    }
    out[std::stoi(std::string(fields[0]))] = std::string(fields[1]) + ":" + std::string(fields[2]);
  }
  return out;
}

// The degraded frames that must be right: all of issue 12's acceptance levels (the dim camera,
// tilt 3 and 5 degrees, height -30 and +30 mm, 1 m/s + 90 deg/s, interlaced at 0.5 m/s, 2
// occluded, 5 false corners). Before the photometric extraction and the search by bearings only
// the last three were.
const std::set<std::string> kSolvedToday = {"dim:1",          "tilt:3",     "tilt:5",
                                            "height:-30",     "height:30",  "blur:1",
                                            "interlaced:0.5", "occluded:2", "false-corners:5"};

struct Errors {
  double planarMm, heightMm, angleDeg;
};

Errors errorsOf(const Pose<double>& p, const Pose<double>& truth) {
  Errors e{(p.t - truth.t).head<2>().norm(), std::abs(p.t.z() - truth.t.z()), 0};
  for (int k = 0; k < 3; ++k)
    e.angleDeg =
        std::max(e.angleDeg, std::abs(std::remainder(radToDeg(p.r[k] - truth.r[k]), 360.0)));
  return e;
}

// Property: on every recorded degraded frame the pose is either valid and within 5 mm and
// 0.1 degrees (each axis), or invalid; a valid pose more than 50 mm or 1 degree off (confident
// wrong) never comes out. The degradations solved today must all be right, and the right frames
// within about twice the errors they give today.
TEST(DegradedFrames, NeverConfidentlyWrongAndRightWhereSolved) {
  const auto frames = test::recordedFrames("degraded");
  const auto kinds =
      loadDegradations(SYCLOP_SOURCE_DIR "/tests/data/frames/degraded/degradations.csv");
  ASSERT_FALSE(frames.empty());
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  std::map<std::string, std::pair<int, int>> rightOf;  // kind -> (right, frames)
  Errors worst{0, 0, 0};                               // over the right frames
  for (const auto& f : frames) {
    const auto kind = kinds.find(f.truth.frame);
    ASSERT_NE(kind, kinds.end()) << "frame " << f.truth.frame << " not in degradations.csv";
    const LocalizeResult r = loc.locate(f.image.view());
    const Errors e = errorsOf(r.pose, f.truth.pose);
    const double mm = std::max(e.planarMm, e.heightMm);
    const bool right = r.valid && mm <= 5 && e.angleDeg <= 0.1;
    if (r.valid)
      std::printf("frame %2d %-16s valid, planar %.3f mm, z %.3f mm, angle %.4f deg\n",
                  f.truth.frame, kind->second.c_str(), e.planarMm, e.heightMm, e.angleDeg);
    else
      std::printf("frame %2d %-16s invalid: %s\n", f.truth.frame, kind->second.c_str(),
                  localizeStatusName(r.status));
    const std::string where = "frame " + std::to_string(f.truth.frame) + " (" + kind->second + ")";
    EXPECT_FALSE(r.valid && (mm > 50 || e.angleDeg > 1))
        << where << ": confidently wrong by " << e.planarMm << " mm, " << e.angleDeg << " deg";
    if (kSolvedToday.count(kind->second))
      EXPECT_TRUE(right) << where << ": " << localizeStatusName(r.status) << ", " << e.planarMm
                         << " mm, " << e.angleDeg << " deg";
    else
      EXPECT_TRUE(right || (!r.valid && r.status != LocalizeStatus::kOk))
          << where << ": valid but off by " << e.planarMm << " mm, " << e.angleDeg << " deg";
    auto& [n, total] = rightOf[kind->second];
    n += right;
    ++total;
    if (right)
      worst = {std::max(worst.planarMm, e.planarMm), std::max(worst.heightMm, e.heightMm),
               std::max(worst.angleDeg, e.angleDeg)};
  }
  std::printf("right frames: worst planar %.3f mm, z %.3f mm, angle %.4f deg\n", worst.planarMm,
              worst.heightMm, worst.angleDeg);
  // About twice the measured 0.241 mm (interlaced:0.5), 0.067 mm, 0.0042 degree: "right" (5 mm,
  // 0.1 degree) is the class, twenty times what these frames give.
  EXPECT_LE(worst.planarMm, 0.5);
  EXPECT_LE(worst.heightMm, 0.14);
  EXPECT_LE(worst.angleDeg, 0.0085);
  for (const auto& [kind, count] : rightOf)
    std::printf("%-16s %d/%d right%s\n", kind.c_str(), count.first, count.second,
                kSolvedToday.count(kind) ? "" : " (not required yet; the others were refused)");
}

}  // namespace
}  // namespace syclop
