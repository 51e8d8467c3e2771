// `syclop project` / `syclop backproject` as a user runs them: SPEC §5 numbers out, and bad
// input refused with one line naming what is wrong, with nothing on stdout.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "run_command.hpp"

namespace syclop {
namespace {

using test::runTool;

const std::string kSensor = "--sensor board/sensors/syclop-paper.toml";
const std::string kPose = "--pose 1000,900,513,0,0,106";
const std::string kPoints =
    "2000 900 513\n1000 2000 450\n300 300 600\n1000 900 1500\n1100 900 300\n";

std::vector<std::vector<double>> numbers(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::vector<double> row;
    for (double v; fields >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

// Property: the "done when" command prints the §5 pixels (4 decimals at least) and
// `invalid` for the two points the mirror does not show, in input order.
TEST(CliProject, PrintsSpecSection5) {
  const auto r = runTool(SYCLOP_CLI, "project " + kSensor + " " + kPose, kPoints);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const auto rows = numbers(r.out);
  ASSERT_EQ(rows.size(), 5u) << r.out;
  const double expected[3][2] = {{350.8507, 138.2046}, {494.8264, 255.0796}, {297.4653, 491.5441}};
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(rows[i].size(), 2u);
    EXPECT_NEAR(rows[i][0], expected[i][0], 1e-4);
    EXPECT_NEAR(rows[i][1], expected[i][1], 1e-4);
  }
  EXPECT_NE(r.out.find("\ninvalid\ninvalid\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("350.8507"), std::string::npos) << r.out;
}

// Property: --exact projects with true reflection: within the ~0.6 px virtual-point gap of the
// default projection, and not identical to it.
TEST(CliProject, ExactModel) {
  const auto v = runTool(SYCLOP_CLI, "project " + kSensor + " " + kPose, kPoints);
  const auto e = runTool(SYCLOP_CLI, "project --exact " + kSensor + " " + kPose, kPoints);
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const auto a = numbers(v.out);
  const auto b = numbers(e.out);
  ASSERT_EQ(b.size(), 5u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::hypot(a[i][0] - b[i][0], a[i][1] - b[i][1]), 0.6);
    EXPECT_NE(a[i], b[i]);
  }
}

// Property: backproject gives the §5 mirror point and direction for pixel (500, 300), and
// `invalid` for a pixel off the mirror.
TEST(CliBackproject, PrintsSpecSection5) {
  const auto r = runTool(SYCLOP_CLI, "backproject " + kSensor + " " + kPose, "500 300\n5 5\n");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = numbers(r.out);
  ASSERT_EQ(rows.size(), 2u);
  const std::vector<double> expected = {989.6537, 922.5127, 533.6470, -0.4159, 0.9063, -0.0749};
  ASSERT_EQ(rows[0].size(), 6u);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(rows[0][k], expected[k], 1e-4);
  EXPECT_NE(r.out.find("\ninvalid\n"), std::string::npos);
}

// Property: each bad input gives exactly the stated error, a non-zero exit and no stdout.
TEST(CliProject, BadInputIsRefused) {
  struct Case {
    std::string args, input, error;
  };
  const std::vector<Case> cases = {
      {"project " + kSensor + " " + kPose, "1 2 3\n1 2\n",
       "syclop: stdin:2: expected 3 numbers, got 2 (expected 'x y z')\n"},
      {"project " + kSensor + " " + kPose, "1 2 3\n\n",
       "syclop: stdin:2: expected 3 numbers, got 0 (expected 'x y z')\n"},
      {"project " + kSensor + " " + kPose, "1 abc 3\n",
       "syclop: stdin:1: 'abc' is not a finite number (expected 'x y z')\n"},
      {"project " + kSensor + " " + kPose, "1 2 nan\n",
       "syclop: stdin:1: 'nan' is not a finite number (expected 'x y z')\n"},
      {"backproject " + kSensor + " " + kPose, "500 300 1\n",
       "syclop: stdin:1: expected 2 numbers, got 3 (expected 'u v')\n"},
      {"project " + kSensor + " --pose 1,2,3", "",
       "syclop: --pose '1,2,3': expected 6 numbers, got 3 (expected X,Y,Z,RX,RY,RZ in mm and "
       "degrees)\n"},
      {"project " + kSensor + " --pose 1,2,3,4,5,x", "",
       "syclop: --pose '1,2,3,4,5,x': 'x' is not a finite number (expected X,Y,Z,RX,RY,RZ in mm "
       "and degrees)\n"},
      {"project --sensor /nonexistent.toml " + kPose, "1 2 3\n",
       "syclop: /nonexistent.toml: cannot open sensor file (No such file or directory)\n"},
      {"project --sensor tests/data/sensors/broken.toml " + kPose, "1 2 3\n",
       "syclop: tests/data/sensors/broken.toml:3: TOML syntax error: Error while parsing key-value "
       "pair: expected value, saw '\\n'\n"},
  };
  for (const Case& c : cases) {
    const auto r = runTool(SYCLOP_CLI, c.args, c.input);
    EXPECT_EQ(r.exitCode, 1) << c.args;
    EXPECT_EQ(r.out, "") << c.args;
    EXPECT_EQ(r.err, c.error) << c.args;
  }
}

// Property: every subcommand documents itself with --help; a missing required option or an
// unknown subcommand is a usage error.
TEST(Cli, HelpAndUsage) {
  for (const char* cmd : {"", "project ", "backproject "}) {
    const auto r = runTool(SYCLOP_CLI, std::string(cmd) + "--help");
    EXPECT_EQ(r.exitCode, 0) << cmd;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd;
  }
  EXPECT_NE(runTool(SYCLOP_CLI, "project " + kPose).exitCode, 0);
  EXPECT_NE(runTool(SYCLOP_CLI, "frobnicate").exitCode, 0);
}

}  // namespace
}  // namespace syclop
