// Ground-truth poses of recorded frames: truth.csv, `frame,x,y,z,rx,ry,rz` (one header line;
// mm and degrees), frame N stored beside it as frame_NN.pgm (or, when there is no such file,
// frame_NN.png).
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

struct TruthPose {
  int frame = 0;
  Pose<double> pose;  // radians inside
  std::string image;  // path of the frame's image file (.pgm, or .png when only that exists)
};

// The ranges of a truth row: frame numbers 0..kMaxTruthFrame, positions within 100 m of the origin
// (mm, the range of map coordinates), angles within one turn either way (degrees).
inline constexpr int kMaxTruthFrame = 99999;
inline constexpr double kMaxTruthPositionMm = 100000;
inline constexpr double kMaxTruthAngleDeg = 360;

// Reads `dir`/truth.csv; errors name the file and line.
Result<std::vector<TruthPose>> loadTruth(const std::string& dir);

// truth.csv text; `dir` is where the frames' images are looked for, `name` stands for the file.
Result<std::vector<TruthPose>> parseTruth(const std::string& text, const std::string& dir,
                                          const std::string& name);

}  // namespace syclop
