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

// Reads `dir`/truth.csv; errors name the file and line.
Result<std::vector<TruthPose>> loadTruth(const std::string& dir);

}  // namespace syclop
