// A map at the landmark limit (issue 13): a floor plan with 4096 landmarks loads, its base
// builds and maps back, and the localizer starts on it and answers a frame; the 4097th is
// refused before anything is built.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "run_command.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

// A 16 x 16 m room with `count` landmarks along its four walls, on two rows, their 8 mm
// squares 30 mm apart (this is about the limit, not about localizing among them).
std::string roomPlan(int count) {
  std::string plan =
      "wall 0 0 16000 0 2400\nwall 16000 0 16000 16000 2400\n"
      "wall 16000 16000 0 16000 2400\nwall 0 16000 0 0 2400\n";
  for (int i = 0; i < count; ++i) {
    const int side = i % 4;
    const int k = i / 4;  // along the side: 512 a row
    const double u = 300 + 30.0 * (k % 512);
    const int z = k < 512 ? 480 : 540;
    const double x = side == 0 ? u : side == 1 ? 16000 : side == 2 ? 16000 - u : 0;
    const double y = side == 0 ? 0 : side == 1 ? u : side == 2 ? 16000 : 16000 - u;
    plan += "landmark " + std::to_string(i + 1) + " " + std::to_string(x) + " " +
            std::to_string(y) + " " + std::to_string(z) + " 8 8\n";
  }
  return plan;
}

TEST(CliLargeMap, FourThousandNinetySixLandmarksLoadAndBuild) {
  const std::string dir = testing::TempDir() + "/syclop-large-" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir + "/map");
  std::ofstream(dir + "/map/floorplan.txt") << roomPlan(4096);
  const std::string sensor = " --sensor board/sensors/syclop-paper.toml --map " + dir + "/map";
  const test::CommandResult built = test::runTool(
      SYCLOP_CLI, "base build" + sensor + " --grid 1000 --cell 500 -o " + dir + "/large.base");
  ASSERT_EQ(built.exitCode, 0) << built.err;
  EXPECT_NE(built.out.find("4096 landmarks"), std::string::npos) << built.out;
  const test::CommandResult frame = test::runTool(
      SYCLOP_CLI, "render" + sensor + " --pose 8000,8000,511.5,0,0,30 -o " + dir + "/f.pgm");
  ASSERT_EQ(frame.exitCode, 0) << frame.err;
  // The localizer starts on the base and gives the frame a verdict (one JSON line).
  const test::CommandResult located = test::runTool(
      SYCLOP_CLI, "locate" + sensor + " --base " + dir + "/large.base " + dir + "/f.pgm");
  EXPECT_NE(located.out.find("\"frame\""), std::string::npos) << located.out << located.err;
  EXPECT_TRUE(located.exitCode == 0 || located.exitCode == 1) << located.err;

  // One more is refused on its own line, and nothing is written.
  std::ofstream(dir + "/map/floorplan.txt") << roomPlan(4097);
  const test::CommandResult refused = test::runTool(
      SYCLOP_CLI, "base build" + sensor + " --grid 1000 --cell 500 -o " + dir + "/more.base");
  EXPECT_NE(refused.exitCode, 0);
  EXPECT_NE(refused.err.find("landmark 4097: a map holds at most 4096 landmarks"),
            std::string::npos)
      << refused.err;
  EXPECT_FALSE(fs::exists(dir + "/more.base"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace syclop
