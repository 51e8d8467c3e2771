// The README's walkthrough, "From an empty room to a localized robot", run end to end on the
// tape-room: print the targets; write the floor plan as measured with a tape (landmarks up to
// 30 mm off along their wall and in height, three measured exactly); drive and grab 20 frames
// (here rendered from the true room); survey; build the base; localize; check the map.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "run_command.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;
using test::runTool;

const std::string kSensor = "board/sensors/syclop-paper.toml";
const std::string kRoom = "board/maps/tape-room";
constexpr double kHeight = 511.5;  // the sensor's apex above the floor, mm (the base's default)

struct Frame {
  std::string path;
  Pose<double> truth;
};

std::string poseArg(const Pose<double>& p) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.2f,%.2f,%.3f,%.3f,%.3f,%.3f", p.t.x(), p.t.y(), p.t.z(),
                radToDeg(p.r.x()), radToDeg(p.r.y()), radToDeg(p.r.z()));
  return buf;
}

// Renders frame `name` of the true room at `pose`, as the camera would grab it.
Frame grab(const std::string& dir, const std::string& name, const Pose<double>& pose, int seed) {
  const std::string path = dir + "/" + name + ".pgm";
  const auto r = runTool(SYCLOP_CLI, "render --sensor " + kSensor + " --map " + kRoom + " --pose " +
                                         poseArg(pose) + " --blur 0.7 --noise 2" + " --seed " +
                                         std::to_string(seed) + " -o " + path);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return {path, pose};
}

// The floor plan as a person measured it: every landmark but the exact ones moved up to 30 mm
// along its wall and up to 30 mm in height (a tape reads a target's distance from the wall
// itself right).
std::string measuredPlan(const std::string& truePlan, const std::vector<int>& exact,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> error(-30, 30);
  std::istringstream in(truePlan);
  std::string out;
  const std::regex landmark(R"(^landmark +(\d+) +(\S+) +(\S+) +(\S+)(.*)$)");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_match(line, m, landmark) ||
        std::find(exact.begin(), exact.end(), std::stoi(m[1])) != exact.end()) {
      out += line + "\n";
      continue;
    }
    double x = std::stod(m[2]);
    double y = std::stod(m[3]);
    const double z = std::stod(m[4]) + error(rng);
    // Along the wall: the wall runs in y where x is on a wall line (0 or 4000), else in x.
    if (x == 0 || x == 4000)
      y += error(rng);
    else
      x += error(rng);
    char buf[160];
    std::snprintf(buf, sizeof buf, "landmark %s %.1f %.1f %.1f", m[1].str().c_str(), x, y, z);
    out += buf + std::string("\n");
  }
  return out;
}

double field(const std::string& line, const std::string& key) {
  const size_t at = line.find("\"" + key + "\":");
  return at == std::string::npos ? NAN : std::atof(line.c_str() + at + key.size() + 3);
}

std::string lastLine(std::string text) {
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text.substr(text.find_last_of('\n') + 1);
}

// Worst planar error (mm) of the frames localized with `map`; every frame must be valid.
double worstPlanar(const std::string& map, const std::string& base,
                   const std::vector<Frame>& frames) {
  std::string args = "locate --sensor " + kSensor + " --map " + map + " --base " + base;
  for (const Frame& f : frames) args += " " + f.path;
  const auto r = runTool(SYCLOP_CLI, args);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  std::istringstream lines(r.out);
  double worst = 0;
  size_t n = 0;
  for (std::string line; std::getline(lines, line) && n < frames.size(); ++n) {
    EXPECT_NE(line.find("\"valid\":true"), std::string::npos) << line;
    const Vec3<double>& t = frames[n].truth.t;
    worst = std::max(worst, std::hypot(field(line, "x") - t.x(), field(line, "y") - t.y()));
  }
  EXPECT_EQ(n, frames.size());
  return worst;
}

TEST(Walkthrough, FromAnEmptyRoomToALocalizedRobot) {
  const std::string dir = testing::TempDir() + "/syclop-walkthrough-" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir + "/measured");
  fs::create_directories(dir + "/frames");

  // 1. Check the plan: every position of the floor sees enough landmarks (measured on the
  // tape-room: 208 free positions, at least 14 visible, sigma at most 0.94 mm for 0.05 px).
  const auto covered = runTool(SYCLOP_CLI, "map coverage --sensor " + kSensor + " --map " + kRoom +
                                               " -o " + dir + "/coverage.png");
  ASSERT_EQ(covered.exitCode, 0) << covered.err;
  EXPECT_NE(covered.out.find("\"impossible\":0,"), std::string::npos) << covered.out;
  EXPECT_NE(covered.out.find("\"weak\":0}"), std::string::npos) << covered.out;

  // Then print the targets.
  const auto printed =
      runTool(SYCLOP_CLI, "targets --map " + kRoom + " -o " + dir + "/targets.pdf");
  ASSERT_EQ(printed.exitCode, 0) << printed.err;
  EXPECT_GT(fs::file_size(dir + "/targets.pdf"), 1000u);

  // 2. Place them and measure roughly: the floor plan as written with a tape.
  const std::string truePlan = test::slurp(SYCLOP_SOURCE_DIR "/" + kRoom + "/floorplan.txt");
  std::ofstream(dir + "/measured/floorplan.txt") << measuredPlan(truePlan, {1, 7, 12}, 17);

  // 3. Drive about the room and grab 20 frames (a loop through the middle of the room).
  std::vector<std::string> drive;
  for (int k = 0; k < 20; ++k) {
    const double a = 2 * kPi<double> * k / 20;
    Pose<double> p;
    p.t << 2000 + 1150 * std::cos(a), 1500 + 750 * std::sin(a), kHeight + 2 * std::sin(3 * a);
    p.r << degToRad(0.5 * std::sin(2 * a)), degToRad(0.5 * std::cos(3 * a)), a + kPi<double> / 2;
    drive.push_back(grab(dir + "/frames", "drive_" + std::to_string(k), p, 300 + k).path);
  }

  // 4. Survey: exact landmarks 1 (south wall), 7 (east) and 12 (north).
  std::string surveyArgs = "map survey --sensor " + kSensor + " --map " + dir +
                           "/measured --fixed 1,7,12 -o " + dir + "/surveyed";
  for (const std::string& f : drive) surveyArgs += " " + f;
  const auto t0 = std::chrono::steady_clock::now();
  const auto surveyed = runTool(SYCLOP_CLI, surveyArgs);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(surveyed.exitCode, 0) << surveyed.err << surveyed.out;
  const std::string summary = lastLine(surveyed.out);
  EXPECT_EQ(field(summary, "landmarks"), 17) << summary;
  EXPECT_EQ(field(summary, "frames"), 20) << summary;
  // The map's cost at the drive's frames and the frames for 10 % (measured 29.5 % and 65): the
  // technician is told that 20 frames of this loop are not enough.
  EXPECT_GT(field(summary, "map_cost_pct"), 15) << summary;
  EXPECT_LT(field(summary, "map_cost_pct"), 60) << summary;
  EXPECT_GT(field(summary, "frames_for_10pct"), 32) << summary;
  EXPECT_LT(field(summary, "frames_for_10pct"), 130) << summary;
  auto truth = loadMapLandmarks(SYCLOP_SOURCE_DIR "/" + kRoom);
  auto result = loadMapLandmarks(dir + "/surveyed");
  ASSERT_TRUE(truth.ok() && result.ok());
  double worst = 0;
  for (size_t l = 0; l < truth->size(); ++l)
    worst = std::max(worst, ((*result)[l].position - (*truth)[l].position).norm());
  std::printf("survey: %s (%.2f s for 20 frames x 17 landmarks), worst landmark %.3f mm\n",
              summary.c_str(), seconds, worst);
  EXPECT_LT(worst, 2.0);  // the issue's target
  EXPECT_LT(worst, 1.1);  // 2x the measured 0.57 mm

  // 5. Build the base from the surveyed map, and from the true one to compare.
  for (const std::string map : {dir + "/surveyed", std::string(kRoom)}) {
    const std::string base = dir + (map == kRoom ? "/true.base" : "/room.base");
    const auto built =
        runTool(SYCLOP_CLI, "base build --sensor " + kSensor + " --map " + map + " -o " + base);
    ASSERT_EQ(built.exitCode, 0) << built.err;
  }

  // 6. Localize frames grabbed elsewhere in the room: as accurate as with the true map.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(1100, 2900), y(900, 2100), turn(0, 360), tilt(-1, 1);
  std::vector<Frame> test;
  for (int k = 0; k < 10; ++k) {
    Pose<double> p;
    p.t << x(rng), y(rng), kHeight;
    p.r << degToRad(tilt(rng)), degToRad(tilt(rng)), degToRad(turn(rng));
    test.push_back(grab(dir + "/frames", "test_" + std::to_string(k), p, 400 + k));
  }
  const double withTrue = worstPlanar(kRoom, dir + "/true.base", test);
  const double withSurveyed = worstPlanar(dir + "/surveyed", dir + "/room.base", test);
  std::printf("worst planar error: true map %.3f mm, surveyed map %.3f mm\n", withTrue,
              withSurveyed);
  // Measured: 0.085 mm with the true map, 0.37 mm with the surveyed one. The survey moves the
  // wall targets 0.3..0.5 mm into the room (about 3 sigma, all the same way): the extraction's
  // small systematic error on these obliquely seen corners is absorbed by the free landmarks'
  // range, which only the azimuths across frames fix; the localizer then meets it again.
  EXPECT_LT(withTrue, 0.3);
  EXPECT_LT(withSurveyed, 0.85);

  // 7. Check the map against the frames: nothing stands out.
  std::string checkArgs = "map check --sensor " + kSensor + " --map " + dir + "/surveyed";
  for (const Frame& f : test) checkArgs += " " + f.path;
  const auto checked = runTool(SYCLOP_CLI, checkArgs);
  ASSERT_EQ(checked.exitCode, 0) << checked.err;
  EXPECT_NE(lastLine(checked.out).find("\"flagged\":[]"), std::string::npos) << checked.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace syclop
