// `syclop experiment office` on the recorded office-floor frames (issue 13): the drive tracked
// through both doorways, the kidnap re-localized on its frame, every random pose (tilted up to a
// degree) valid, nothing confidently wrong. The figures are held about 2x from what they measure,
// so that a regression fails.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "run_command.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

TEST(CliOffice, DriveTrackedKidnapRelocalizedNothingConfidentlyWrong) {
  const std::string dir = testing::TempDir() + "/syclop-office-" + std::to_string(getpid());
  fs::remove_all(dir);
  const test::CommandResult r =
      test::runTool(SYCLOP_CLI, "experiment office --map " SYCLOP_OFFICE_MAP " --out " + dir);
  const nlohmann::json j = nlohmann::json::parse(test::lastLine(r.out));
  std::printf("%s", r.out.c_str());
  // Measured 2026-12-24: 60 frames, all valid; drive 35/35 valid, 31 tracked (the first found
  // globally, 3 re-localized where the drive turns 90 degrees in place between two frames),
  // worst 2.37 mm, 0.045 degrees; the kidnap re-localized; the 24 random poses valid (the 9 tilted
  // 0.6..1 degree through the tilt sweep), none wrong.
  EXPECT_EQ(j["frames"].get<int>(), 60);
  EXPECT_EQ(j["wrong"].get<int>(), 0) << "a confident wrong pose";
  EXPECT_EQ(j["drive_valid"].get<int>(), 35);
  EXPECT_GE(j["drive_tracked"].get<int>(), 28);
  EXPECT_TRUE(j["kidnap_relocalized"].get<bool>());
  EXPECT_EQ(j["random_valid"].get<int>(), 24);
  EXPECT_LE(j["max_planar_mm"].get<double>(), 4.8);  // the 5 mm; measured 2.37
  EXPECT_LE(j["max_rz_deg"].get<double>(), 0.1);
  EXPECT_EQ(j["valid"].get<int>(), 60);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  for (const char* f : {"/office.csv", "/office.png", "/office.svg"})
    EXPECT_GT(fs::file_size(dir + f), 1000u) << f;
}

}  // namespace
}  // namespace syclop
