// Shared pieces of the simulator tests: the committed map, the recorded poses, the sensor.
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop::test {

// board/maps/<name>, loaded once per process; aborts the test binary if it does not load.
const Map& committedMap(const std::string& name);

// board/sensors/syclop-paper.toml.
SensorParams<double> paperSensorFile();

struct RecordedFrame {
  int frame = 0;
  Pose<double> pose;       // radians
  std::string image;       // path of the PGM
  std::uint64_t seed = 0;  // noise seed it was rendered with (tests/data/frames/regenerate.sh)
};

// tests/data/frames/<set>/truth.csv with the frames' paths and seeds.
std::vector<RecordedFrame> recordedFrames(const std::string& set);

}  // namespace syclop::test
