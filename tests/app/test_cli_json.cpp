// Every JSON line `syclop locate` prints is strict JSON (parsed here by nlohmann-json, which
// refuses NaN, Infinity and raw control characters), also for frames in which nothing is found:
// an all-black and an all-white frame are invalid with their status (the reason), and a
// recorded frame after them is still localized.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.hpp"
#include "syclop/formats/image_io.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

TEST(StrictJson, LocateLinesParseForFramesWithNothingInThem) {
  const std::string dir = testing::TempDir() + "/syclop-json-" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_TRUE(writeImage(dir + "/black.pgm", Image(768, 576, 0)).ok());
  ASSERT_TRUE(writeImage(dir + "/white.pgm", Image(768, 576, 255)).ok());
  const std::string maps = " --sensor board/sensors/syclop-paper.toml --map board/maps/paper-lab";
  const auto base = test::runTool(SYCLOP_CLI, "base build" + maps + " -o " + dir + "/lab.base");
  ASSERT_EQ(base.exitCode, 0) << base.err;
  const auto r = test::runTool(SYCLOP_CLI, "locate" + maps + " --base " + dir + "/lab.base " + dir +
                                               "/black.pgm " + dir + "/white.pgm " +
                                               "tests/data/frames/table4/frame_01.pgm");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> parsed;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] != '{') continue;  // progress lines, if any
    try {
      parsed.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::exception& e) {
      ADD_FAILURE() << "not strict JSON: " << line << " (" << e.what() << ")";
    }
  }
  ASSERT_EQ(parsed.size(), 3u) << r.out;
  for (int k = 0; k < 2; ++k) {
    EXPECT_FALSE(parsed[size_t(k)]["valid"].get<bool>()) << parsed[size_t(k)];
    EXPECT_TRUE(parsed[size_t(k)]["status"].is_string()) << parsed[size_t(k)];  // the reason
  }
  EXPECT_TRUE(parsed[2]["valid"].get<bool>()) << parsed[2];
  fs::remove_all(dir);
}

}  // namespace
}  // namespace syclop
