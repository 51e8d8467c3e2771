// truth.csv of recorded frames.
#include "syclop/formats/truth_file.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "syclop/formats/text_parse.hpp"

namespace syclop {

Result<std::vector<TruthPose>> loadTruth(const std::string& dir) {
  const std::string path = dir + "/truth.csv";
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open"};
  std::string line;
  if (!std::getline(in, line) || line != "frame,x,y,z,rx,ry,rz")
    return Error{path + ":1: expected the header 'frame,x,y,z,rx,ry,rz'"};
  std::vector<TruthPose> out;
  for (int n = 2; std::getline(in, line); ++n) {
    double v[7];
    std::string why;
    if (!parseNumberList(line, ',', v, &why))
      return Error{path + ":" + std::to_string(n) + ": " + why};
    if (v[0] != double(int(v[0])) || v[0] < 0 || v[0] > 99999)
      return Error{path + ":" + std::to_string(n) + ": frame must be a whole number"};
    for (const TruthPose& t : out)
      if (t.frame == int(v[0]))
        return Error{path + ":" + std::to_string(n) + ": duplicate frame " +
                     std::to_string(int(v[0]))};
    TruthPose t;
    t.frame = int(v[0]);
    t.pose.t << v[1], v[2], v[3];
    t.pose.r << degToRad(v[4]), degToRad(v[5]), degToRad(v[6]);
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%02d", t.frame);
    t.image = dir + name + ".pgm";
    // PNG keeps noisy frames at half a PGM's size (the recorded degraded frames).
    if (!std::filesystem::exists(t.image) && std::filesystem::exists(dir + name + ".png"))
      t.image = dir + name + ".png";
    out.push_back(t);
  }
  if (out.empty()) return Error{path + ": no frames"};
  return out;
}

}  // namespace syclop
