// syclopd_replay: the real daemon over the recorded Table 4 frames (board/config/
// replay-table4.toml) into a candump log, decoded with the DBC (tests/hal/can's reader, apart
// from the production codec); every frame must give a valid pose within the localization
// issue's accuracy of truth.csv.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "../../hal/can/dbc_reader.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/protocol.hpp"
#include "syclop/formats/truth_file.hpp"

namespace syclop::test {
namespace {

// The localization issue's targets on the Table 4 frames (the paper: 16.5 mm worst, 10.5 mm
// RMS, 0.3 degrees): 5 mm worst and 2 mm RMS in the plane, 0.1 degree in rz; z and the tilts
// within the same budget.
constexpr double kMaxPlanarErrorMm = 5.0;
constexpr double kMaxPlanarRmsMm = 2.0;
constexpr double kMaxZErrorMm = 5.0;
constexpr double kMaxAngleErrorDeg = 0.1;

const std::string kFrames = SYCLOP_SOURCE_DIR "/tests/data/frames/table4";

struct Row {
  double v[6];  // x y z mm, rx ry rz degrees
};

double wrapDeg(double d) {
  return std::fmod(d + 540.0, 360.0) - 180.0;
}

TEST(SyclopdReplay, EveryTable4PoseWithinAccuracy) {
  ASSERT_TRUE(std::filesystem::exists(kFrames + "/truth.csv")) << kFrames << ": no recorded frames";
  Result<std::vector<TruthPose>> rows = loadTruth(kFrames);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  std::map<long, Row> truth;
  for (const TruthPose& t : *rows)
    truth[t.frame] = {{t.pose.t.x(), t.pose.t.y(), t.pose.t.z(), radToDeg(t.pose.r.x()),
                       radToDeg(t.pose.r.y()), radToDeg(t.pose.r.z())}};
  ASSERT_FALSE(truth.empty());

  const std::string log = (std::filesystem::temp_directory_path() /
                           ("syclopd_replay_" + std::to_string(::getpid()) + ".log"))
                              .string();
  const std::string cmd = std::string(SYCLOPD) +
                          " --config " SYCLOP_SOURCE_DIR
                          "/board/config/replay-table4.toml --can-log " +
                          log + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  Result<Dbc> dbc = loadDbc(SYCLOP_SOURCE_DIR "/board/can/syclop.dbc");
  ASSERT_TRUE(dbc.ok()) << dbc.error().message;
  Result<std::vector<CandumpRecord>> records = loadCandumpLog(log);
  ASSERT_TRUE(records.ok()) << records.error().message;
  std::filesystem::remove(log);

  // Decode every frame with the DBC; a group is Status .. Quality.
  std::map<std::string, double> group;
  std::vector<std::map<std::string, double>> groups;
  for (const CandumpRecord& r : *records) {
    for (const DbcMessage& m : dbc->messages) {
      if (m.id != r.frame.id) continue;
      if (m.name == "SYCLOP_Status") group.clear();
      for (const DbcSignal& s : m.signals) {
        const std::int64_t raw = dbcExtract(r.frame.data, s);
        const auto invalid = s.values.find(raw);
        group[s.name] = invalid != s.values.end() && invalid->second == "Invalid"
                            ? std::nan("")
                            : dbcPhysical(s, raw);
      }
      if (m.name == "SYCLOP_Quality") groups.push_back(group);
    }
  }
  const long first = truth.begin()->first;
  std::map<long, bool> seen;
  double sumSq = 0;
  int n = 0;
  for (const auto& g : groups) {
    if (g.at("Reason") == 14) continue;  // Stopping
    const long frame = first + long(g.at("FrameSeq"));
    ASSERT_EQ(g.at("Valid"), 1) << "frame " << frame << ": reason " << g.at("Reason");
    ASSERT_TRUE(truth.count(frame)) << "frame " << frame << " not in truth.csv";
    const Row& t = truth[frame];
    const double planar = std::hypot(g.at("X") - t.v[0], g.at("Y") - t.v[1]);
    EXPECT_LE(planar, kMaxPlanarErrorMm) << "frame " << frame;
    EXPECT_LE(std::abs(g.at("Z") - t.v[2]), kMaxZErrorMm) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Rx") - t.v[3])), kMaxAngleErrorDeg) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Ry") - t.v[4])), kMaxAngleErrorDeg) << "frame " << frame;
    EXPECT_LE(std::abs(wrapDeg(g.at("Rz") - t.v[5])), kMaxAngleErrorDeg) << "frame " << frame;
    sumSq += planar * planar;
    ++n;
    seen[frame] = true;
  }
  EXPECT_EQ(seen.size(), truth.size()) << "every recorded frame must give a valid pose";
  ASSERT_GT(n, 0);
  EXPECT_LE(std::sqrt(sumSq / n), kMaxPlanarRmsMm);
}

}  // namespace
}  // namespace syclop::test
