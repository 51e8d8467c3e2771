// `syclop experiment robustness` on a few frames: its files, its JSON line, its independence
// from the thread count, and its refusal of an unknown degradation. (The full sweep is an
// experiment, not a test: README "What frames the localizer needs".)
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "run_command.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;
using test::lastLine;
using test::runTool;

std::string tempDir(const std::string& name) {
  const std::string dir = testing::TempDir() + "/syclop-robustness-" + name;
  fs::remove_all(dir);
  return dir;
}

// robustness.csv without its last column (the localization time).
std::string withoutTimes(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::string out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

constexpr const char* kArgs =
    "experiment robustness --frames 2 --supersample 1 --only noise:0,occluded:2 --seed 3";

// Property: four frames give a CSV row each, a chart per degradation and a last JSON line that
// counts them all, with no confident wrong pose; the same run on one thread and on two writes
// the same rows.
TEST(CliRobustness, WritesItsRowsChartsAndSummaryTheSameOnAnyThreadCount) {
  const std::string one = tempDir("one");
  const std::string two = tempDir("two");
  auto r1 = runTool(SYCLOP_CLI, std::string(kArgs) + " --threads 1 --out " + one);
  ASSERT_EQ(r1.exitCode, 0) << r1.err << r1.out;
  auto r2 = runTool(SYCLOP_CLI, std::string(kArgs) + " --threads 2 --out " + two);
  ASSERT_EQ(r2.exitCode, 0) << r2.err << r2.out;
  const auto summary = nlohmann::json::parse(lastLine(r1.out));
  EXPECT_EQ(summary["frames"], 4);
  EXPECT_EQ(summary["confident_wrong"], 0);
  EXPECT_EQ(int(summary["right"]) + int(summary["off"]) + int(summary["invalid"]), 4);
  EXPECT_EQ(summary["by_degradation"]["occluded"]["frames"], 2);
  const std::string csv = test::slurp(one + "/robustness.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(withoutTimes(csv), withoutTimes(test::slurp(two + "/robustness.csv")));
  for (const char* name : {"noise", "occluded"}) {
    EXPECT_EQ(test::slurp(one + "/robustness-" + name + ".png").substr(1, 3), "PNG") << name;
    EXPECT_NE(test::slurp(one + "/robustness-" + name + ".svg").find("<svg"), std::string::npos);
  }
  // The outputs and nothing else: no temporary of the writer is left.
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(one)) names.insert(entry.path().filename());
  EXPECT_EQ(names,
            (std::set<std::string>{"robustness.csv", "robustness-noise.png", "robustness-noise.svg",
                                   "robustness-occluded.png", "robustness-occluded.svg"}));
}

// Property: an unknown degradation or level is one line naming it, exit code 1, nothing written.
TEST(CliRobustness, AnUnknownDegradationIsOneClearLine) {
  const std::string out = tempDir("bad");
  for (const char* only : {"fog", "tilt:4"}) {
    auto r =
        runTool(SYCLOP_CLI, std::string("experiment robustness --only ") + only + " --out " + out);
    EXPECT_EQ(r.exitCode, 1) << only;
    EXPECT_NE(r.err.find(std::string("--only '") + only + "'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << only;
  }
}

}  // namespace
}  // namespace syclop
