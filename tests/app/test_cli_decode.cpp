// `syclop-decode` as a user runs it on crafted logs: "ok" only for verified groups, the reason
// for every other, and an exit status a script can trust.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop {
namespace {

using namespace syclop::can;
using test::CommandResult;
using test::runTool;

PoseGroup validGroup(std::uint32_t seq) {
  PoseGroup g;
  g.status = {true, Reason::kOk, seq, 25.0};
  g.xy = {1000.0 + 50.0 * seq, 900.0};
  g.zRz = {512.0, 106.0};
  g.tilt = {0.0, 0.0};
  g.quality = {0.3, 12, 0};
  return g;
}

std::vector<CanFrame> stream(int count, std::uint32_t baseId = kDefaultBaseId) {
  GroupEncoder encoder(baseId);
  std::vector<CanFrame> frames;
  for (int i = 0; i < count; ++i)
    for (const CanFrame& f : encoder.encode(validGroup(std::uint32_t(i)))) frames.push_back(f);
  return frames;
}

std::size_t at(int group, MessageKind kind) {
  return std::size_t(group) * kMessageCount + std::size_t(kind);
}

class CliDecode : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/syclop-decode-" + std::to_string(getpid()) + "-" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The frames as a candump -l log in the test's folder; returns its path, quoted for the shell.
  std::string log(const std::vector<CanFrame>& frames, const std::string& name = "bus.log") {
    std::ofstream out(dir_ + "/" + name);
    std::uint64_t t = 1700000000000000;
    for (const CanFrame& f : frames) out << formatCandumpLine({t += 160, "can0", f}) << "\n";
    return "'" + dir_ + "/" + name + "'";
  }

  CommandResult decode(const std::string& args) { return runTool(SYCLOP_DECODE, args); }

  std::string dir_;
};

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The status column of the row of FrameSeq `seq` (rows start with the right-aligned seq).
std::string statusOf(const std::string& out, const std::string& seq) {
  for (const std::string& line : lines(out)) {
    std::istringstream words(line);
    std::string first, second;
    words >> first >> second;
    if (first == seq) return second;
  }
  return "";
}

// Property: a good log gives one "ok" row per group, the summary, exit 0.
TEST_F(CliDecode, GoodLogDecodes) {
  const CommandResult r = decode(log(stream(3)));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* seq : {"0", "1", "2"}) EXPECT_EQ(statusOf(r.out, seq), "ok") << r.out;
  EXPECT_NE(r.out.find("1100.0"), std::string::npos) << r.out;  // x of group 2
  EXPECT_NE(r.out.find("groups: 3 (3 ok, 0 invalid, 0 failed verification)"), std::string::npos)
      << r.out;
}

// Property: swapped PoseXY frames fail both groups on FrameTag (no pose 50 mm off printed); the
// log still decodes (exit 0) unless --strict, which stops at the first failed group.
TEST_F(CliDecode, SwappedPoseXyIsNeverOk) {
  std::vector<CanFrame> frames = stream(5);
  std::swap(frames[at(1, MessageKind::kPoseXy)], frames[at(2, MessageKind::kPoseXy)]);
  const std::string path = log(frames);
  const CommandResult r = decode(path);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(statusOf(r.out, "0"), "ok");
  EXPECT_EQ(statusOf(r.out, "1"), "frame-tag") << r.out;
  EXPECT_EQ(statusOf(r.out, "2"), "frame-tag") << r.out;
  EXPECT_NE(r.out.find("FrameTag 2 in SYCLOP_PoseXY, Status says 1"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("1100.0"), std::string::npos) << r.out;  // group 2's x in group 1's row
  EXPECT_EQ(r.out.find("1050.0"), std::string::npos) << r.out;

  const CommandResult strict = decode(path + " --strict");
  EXPECT_EQ(strict.exitCode, 1);
  EXPECT_EQ(statusOf(strict.out, "1"), "frame-tag");
  EXPECT_EQ(statusOf(strict.out, "2"), "") << "--strict went on past the first failure";
  EXPECT_NE(strict.err.find("--strict: stopped at the first failed group"), std::string::npos);
}

// Property: a lost message gives an "incomplete" row naming it, never an ok row of NaN; in JSON
// its pose is null, and every line is strict JSON.
TEST_F(CliDecode, LostMessageIsIncomplete) {
  std::vector<CanFrame> frames = stream(3);
  frames.erase(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kPoseZRz)));
  const std::string path = log(frames);
  const CommandResult r = decode(path);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(statusOf(r.out, "1"), "incomplete") << r.out;
  EXPECT_NE(r.out.find("missing SYCLOP_PoseZRz"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  EXPECT_EQ(statusOf(r.out, "2"), "ok") << r.out;

  const CommandResult j = decode(path + " --json");
  ASSERT_EQ(j.exitCode, 0) << j.err;
  const std::vector<std::string> rows = lines(j.out);
  ASSERT_EQ(rows.size(), 4u) << j.out;
  const nlohmann::json lost = nlohmann::json::parse(rows[1]);
  EXPECT_EQ(lost["seq"], 1);
  EXPECT_EQ(lost["status"], "incomplete");
  EXPECT_EQ(lost["verified"], false);
  EXPECT_TRUE(lost["x_mm"].is_null());
  EXPECT_EQ(lost["fault"], "missing SYCLOP_PoseZRz");
  const nlohmann::json good = nlohmann::json::parse(rows[2]);
  EXPECT_EQ(good["status"], "ok");
  EXPECT_DOUBLE_EQ(good["x_mm"].get<double>(), 1100.0);
  const nlohmann::json summary = nlohmann::json::parse(rows[3]);
  EXPECT_EQ(summary["groups"], 3);
  EXPECT_EQ(summary["failed"], 1);
  EXPECT_TRUE(summary["planar_rms_mm"].is_null());
}

// Property: when every CRC is wrong every row says so and nothing verified: exit 1.
TEST_F(CliDecode, AllBadCrcFails) {
  std::vector<CanFrame> frames = stream(2);
  for (CanFrame& f : frames) f.data[0] ^= 0x5A;
  const CommandResult r = decode(log(frames));
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(statusOf(r.out, "-"), "bad-crc") << r.out;
  EXPECT_EQ(r.out.find(" ok "), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("no group verified"), std::string::npos) << r.err;
}

// Property: a log that cannot be read (folder, device, missing, malformed) or holds nothing
// gives exit 1 and one line on stderr, and /dev/zero does not hang.
TEST_F(CliDecode, UnreadableOrEmptyLogFails) {
  std::ofstream(dir_ + "/empty.log");
  std::ofstream(dir_ + "/bad.log") << "(1700000000.000001) can0 680#01\nnot a line\n";
  const struct {
    std::string path;
    std::string says;
  } cases[] = {
      {"'" + dir_ + "'", "not a regular file"},
      {"/dev/zero", "/dev/zero: not a regular file"},
      {"'" + dir_ + "/none.log'", "cannot open CAN log"},
      {"'" + dir_ + "/bad.log'", "bad.log:2:"},
      {"'" + dir_ + "/empty.log'", "no group verified (0 frames"},
  };
  for (const auto& c : cases) {
    const CommandResult r = decode(c.path);
    EXPECT_EQ(r.exitCode, 1) << c.path;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.path << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

// Property: --base is checked (a malformed or too high base is a usage error, exit 2) and used.
TEST_F(CliDecode, BaseIdIsCheckedAndUsed) {
  const std::string path = log(stream(2, 0x300));
  for (const char* bad : {"0x6G0", "0x7FA", "", "-1", "12abc"}) {
    const CommandResult r = decode(path + " --base '" + bad + "'");
    EXPECT_EQ(r.exitCode, 2) << bad;
    EXPECT_NE(r.err.find("not a base ID"), std::string::npos) << bad << ": " << r.err;
  }
  EXPECT_EQ(decode(path).exitCode, 1);  // all of another base's IDs: nothing of ours
  const CommandResult hex = decode(path + " --base 0x300");
  EXPECT_EQ(hex.exitCode, 0) << hex.err;
  EXPECT_EQ(statusOf(hex.out, "1"), "ok");
  EXPECT_EQ(decode(path + " --base 768").exitCode, 0);
  EXPECT_EQ(decode("").exitCode, 2);  // no log
}

// Property: --truth puts the truth and the planar error beside each pose; a bad one is exit 1.
TEST_F(CliDecode, TruthIsComparedAndChecked) {
  std::ofstream(dir_ + "/truth.csv") << "frame,x,y,z,rx,ry,rz\n"
                                        "0,1000.3,900,512,0,0,106\n"
                                        "1,1050,900.4,512,0,0,106\n";
  const std::string path = log(stream(2));
  const CommandResult r = decode(path + " --json --truth '" + dir_ + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::vector<std::string> rows = lines(r.out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NEAR(nlohmann::json::parse(rows[0])["dxy_mm"].get<double>(), 0.3, 1e-9);
  EXPECT_NEAR(nlohmann::json::parse(rows[1])["dxy_mm"].get<double>(), 0.4, 1e-9);
  EXPECT_NEAR(nlohmann::json::parse(rows[2])["planar_worst_mm"].get<double>(), 0.4, 1e-9);

  const CommandResult table = decode(path + " --truth '" + dir_ + "/truth.csv'");
  ASSERT_EQ(table.exitCode, 0) << table.err;
  EXPECT_NE(table.out.find("planar error over 2 poses: RMS 0.4 mm, worst 0.4 mm"),
            std::string::npos)
      << table.out;

  const CommandResult bad = decode(path + " --truth '" + dir_ + "/nowhere'");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("--truth:"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace syclop
