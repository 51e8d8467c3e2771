// Shared pieces of the simulator tests.
#include "sim_fixtures.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <memory>

#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/truth_file.hpp"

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
  const std::string dir = SYCLOP_SOURCE_DIR "/tests/data/frames/" + set;
  auto truth = loadTruth(dir);
  if (!truth) {
    ADD_FAILURE() << truth.error().message;
    return {};
  }
  std::vector<RecordedFrame> out;
  for (const TruthPose& t : *truth)
    out.push_back({t.frame, t.pose, t.image, std::uint64_t((set == "random" ? 100 : 0) + t.frame)});
  return out;
}

}  // namespace syclop::test
