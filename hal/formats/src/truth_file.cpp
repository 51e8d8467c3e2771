// truth.csv of recorded frames.
#include "syclop/formats/truth_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop {

Result<std::vector<TruthPose>> parseTruth(const std::string& text, const std::string& dir,
                                          const std::string& name) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != "frame,x,y,z,rx,ry,rz")
    return Error{name + ":1: expected the header 'frame,x,y,z,rx,ry,rz'"};
  std::vector<TruthPose> out;
  std::set<int> frames;  // a set, so that a long file is not checked in quadratic time
  for (int n = 2; std::getline(in, line); ++n) {
    const std::string where = name + ":" + std::to_string(n) + ": ";
    double v[7];
    std::string why;
    if (!parseNumberList(line, ',', v, &why)) return Error{where + why};
    // Compared in double before the narrowing to int, which is only defined inside int's range.
    if (!(v[0] >= 0 && v[0] <= kMaxTruthFrame) || v[0] != double(int(v[0])))
      return Error{where + "frame must be a whole number 0.." + std::to_string(kMaxTruthFrame)};
    TruthPose t;
    t.frame = int(v[0]);
    if (!frames.insert(t.frame).second)
      return Error{where + "duplicate frame " + std::to_string(t.frame)};
    for (int k = 1; k < 7; ++k)
      if (std::abs(v[k]) > (k < 4 ? kMaxTruthPositionMm : kMaxTruthAngleDeg))
        return Error{where + "pose value " + formatNumber(v[k]) + " out of range (" +
                     (k < 4
                          ? "|x|, |y|, |z| <= " + formatNumber(kMaxTruthPositionMm) + " mm"
                          : "|rx|, |ry|, |rz| <= " + formatNumber(kMaxTruthAngleDeg) + " degrees") +
                     ")"};
    t.pose.t << v[1], v[2], v[3];
    t.pose.r << degToRad(v[4]), degToRad(v[5]), degToRad(v[6]);
    char frameName[32];
    std::snprintf(frameName, sizeof frameName, "/frame_%02d", t.frame);
    t.image = dir + frameName + ".pgm";
    // PNG keeps noisy frames at half a PGM's size (the recorded degraded frames).
    std::error_code ignored;
    if (!std::filesystem::exists(t.image, ignored) &&
        std::filesystem::exists(dir + frameName + ".png", ignored))
      t.image = dir + frameName + ".png";
    out.push_back(t);
  }
  if (out.empty()) return Error{name + ": no frames"};
  return out;
}

Result<std::vector<TruthPose>> loadTruth(const std::string& dir) {
  const std::string path = dir + "/truth.csv";
  Result<std::string> text = readTextFile(path, "truth file");
  if (!text) return text.error();
  return parseTruth(*text, dir, path);
}

}  // namespace syclop
