// Shared pieces of the simulator tests.
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "syclop/hal/map_file.hpp"
#include "syclop/hal/sensor_file.hpp"
#include "syclop/hal/text_parse.hpp"

namespace syclop::test {

const Map& committedMap(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Map>> maps;
  auto& slot = maps[name];
  if (!slot) {
    auto m = loadMap(SYCLOP_SOURCE_DIR "/board/maps/" + name);
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      std::abort();
    }
    slot = std::make_unique<Map>(std::move(*m));
  }
  return *slot;
}

SensorParams<double> paperSensorFile() {
  auto s = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
  if (!s) {
    std::fprintf(stderr, "%s\n", s.error().message.c_str());
    std::abort();
  }
  return *s;
}

std::vector<RecordedFrame> recordedFrames(const std::string& set) {
  const std::string dir = SYCLOP_SOURCE_DIR "/tests/data/frames/" + set + "/";
  std::ifstream in(dir + "truth.csv");
  std::vector<RecordedFrame> out;
  std::string line;
  if (!std::getline(in, line) || line != "frame,x,y,z,rx,ry,rz") {
    ADD_FAILURE() << dir << "truth.csv: missing or bad header";
    return out;
  }
  while (std::getline(in, line)) {
    double v[7];
    std::string reason;
    if (!parseNumberList(line, ',', v, &reason)) {
      ADD_FAILURE() << dir << "truth.csv: " << reason;
      return {};
    }
    RecordedFrame f;
    f.frame = int(v[0]);
    f.pose.t << v[1], v[2], v[3];
    f.pose.r << degToRad(v[4]), degToRad(v[5]), degToRad(v[6]);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%02d.pgm", f.frame);
    f.image = dir + name;
    f.seed = std::uint64_t((set == "random" ? 100 : 0) + f.frame);
    out.push_back(f);
  }
  return out;
}

}  // namespace syclop::test
