// `syclop map coverage` as the person placing landmarks runs it: the office floor's acceptance
// (every position of the free floor sees at least 7 landmarks), a wall that hides a half of a
// room, the predicted sigma against a Monte Carlo of noisy solves, and bad input refused with
// nothing written.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "run_command.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/algo/solving/pose_solver.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;
using test::runTool;

const std::string kSensor = "board/sensors/syclop-paper.toml";

std::string tempDir(const std::string& name) {
  const std::string dir =
      testing::TempDir() + "/syclop-coverage-" + std::to_string(getpid()) + "-" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct Row {
  double x = 0, y = 0;
  std::string place;
  int visible = 0;
  double sigmaMm = NAN;
};

std::vector<Row> readCsv(const std::string& path) {
  std::istringstream in(test::slurp(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "x_mm,y_mm,place,visible,sigma_planar_mm,sigma_rz_deg,why");
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string cell[7];
    for (std::string& c : cell) std::getline(f, c, ',');
    rows.push_back(
        {std::stod(cell[0]), std::stod(cell[1]), cell[2], std::stoi(cell[3]), std::stod(cell[4])});
  }
  return rows;
}

TEST(CliCoverage, OfficeFloorEveryFreePositionSeesEightLandmarks) {
  const std::string dir = tempDir("office");
  const test::CommandResult r =
      runTool(SYCLOP_CLI, "map coverage --sensor " + kSensor + " --map " SYCLOP_OFFICE_MAP " -o " +
                              dir + "/cov.png --csv " + dir + "/cov.csv");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::lastLine(r.out));
  // Measured (targets judged by their span along their wall's plane): 1696 free positions of
  // 2301 at 200 mm, min 11 visible (the issue asks 8), median 23; sigma (0.05 px) median
  // 0.17 mm, max 0.82 mm, no weak position.
  EXPECT_GE(j["min_visible"].get<int>(), 8) << r.out;
  EXPECT_EQ(j["impossible"].get<int>(), 0);
  EXPECT_EQ(j["weak"].get<int>(), 0);
  EXPECT_GT(j["floor"].get<int>(), 1500);
  EXPECT_LT(j["max_sigma_planar_mm"].get<double>(), 1.6);
  EXPECT_LT(j["median_sigma_planar_mm"].get<double>(), 0.33);
  for (const char* f : {"/cov.png", "/cov.svg", "/cov-visible.png", "/cov-visible.svg"})
    EXPECT_GT(fs::file_size(dir + f), 10000u) << f;
  const std::vector<Row> rows = readCsv(dir + "/cov.csv");
  EXPECT_EQ(int(rows.size()), j["positions"].get<int>());
  // On the corridor's south wall (y 3500 .. 3600) is not floor, 250 mm (the clearance) or more
  // from its doorways; in the doorways (x 1500 .. 2500, 5500 .. 6500, 9500 .. 10500), 350 mm or
  // more from their jambs, is.
  int inWall = 0;
  int inDoor = 0;
  for (const Row& row : rows) {
    if (std::abs(row.y - 3550) > 60) continue;
    const double door = std::fmod(row.x - 1500 + 4000, 4000);  // 0 .. 1000: in a doorway
    if (door > 350 && door < 650) {
      ++inDoor;
      EXPECT_NE(row.place, "not-floor") << row.x << " " << row.y;
    } else if (door > 1250 && door < 3750) {
      ++inWall;
      EXPECT_EQ(row.place, "not-floor") << row.x << " " << row.y;
    }
  }
  EXPECT_GT(inWall, 30);
  EXPECT_GE(inDoor, 3);
}

// A 6 x 3 m room split by a full wall at x = 3000, its landmarks all in the west half: the east
// half cannot be localized, and the listing says where.
TEST(CliCoverage, AWallThatHidesEveryLandmarkMakesTheOtherSideImpossible) {
  const std::string dir = tempDir("split");
  std::ostringstream plan;
  plan << "wall 0 0 6000 0 2400\nwall 6000 0 6000 3000 2400\nwall 6000 3000 0 3000 2400\n"
          "wall 0 3000 0 0 2400\nwall 3000 0 3000 3000 2400\n";
  int id = 0;
  for (int x = 400; x <= 2600; x += 550) {
    ++id;
    plan << "landmark " << id << " " << x << " 0 " << 480 + 30 * (id % 4) << "\n";
    ++id;
    plan << "landmark " << id << " " << x << " 3000 " << 500 + 30 * (id % 3) << "\n";
  }
  plan << "landmark " << ++id << " 0 1500 560\n";
  plan << "landmark " << ++id << " 6000 1500 560\n";  // the east half's only one
  std::ofstream(dir + "/floorplan.txt") << plan.str();
  const test::CommandResult r =
      runTool(SYCLOP_CLI, "map coverage --sensor " + kSensor + " --map " + dir + " -o " + dir +
                              "/cov.png --csv " + dir + "/cov.csv");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::vector<Row> rows = readCsv(dir + "/cov.csv");
  int east = 0;
  for (const Row& row : rows) {
    if (row.place == "not-floor") continue;
    if (row.x > 3400) {
      ++east;
      EXPECT_EQ(row.place, "impossible") << row.x << " " << row.y;
      EXPECT_LE(row.visible, 1);
    } else if (row.x < 2600 && row.x > 400) {
      EXPECT_NE(row.place, "impossible") << row.x << " " << row.y;
    }
  }
  EXPECT_GT(east, 10);
  // One impossible area, east of the wall.
  EXPECT_NE(r.out.find("impossible (fewer than 6 landmarks"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  x 3"), std::string::npos) << r.out;
}

// The sigma the command predicts is what noisy solves give: at three places of the tape-room,
// the visible landmarks' exact images with 0.05 px of Gaussian noise per coordinate, solved 400
// times; the largest planar standard deviation within 15 % of the prediction.
TEST(CliCoverage, PredictedSigmaIsWhatNoisySolvesGive) {
  const std::string dir = tempDir("mc");
  const test::CommandResult r =
      runTool(SYCLOP_CLI, "map coverage --sensor " + kSensor +
                              " --map board/maps/tape-room --step 500 -o " + dir +
                              "/cov.png --csv " + dir + "/cov.csv");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::vector<Row> rows = readCsv(dir + "/cov.csv");
  auto params = loadSensorFile(SYCLOP_SOURCE_DIR "/" + kSensor);
  ASSERT_TRUE(params.ok());
  auto map = loadMap(SYCLOP_SOURCE_DIR "/board/maps/tape-room");
  ASSERT_TRUE(map.ok()) << map.error().message;
  const SensorModel<double> sensor(*params);
  const Bvh bvh(map->scene);
  const PoseSolver solver(sensor);
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0, 0.05);
  int checked = 0;
  for (std::size_t k = 0; k < rows.size() && checked < 3; k += rows.size() / 5) {
    const Row& row = rows[k];
    if (row.place != "good") continue;
    const Pose<double> pose{Vec3<double>(row.x, row.y, 511.5), Vec3<double>::Zero()};
    std::vector<Correspondence> exact;
    for (const Landmark& l : map->landmarks) {
      Vec2<double> px;
      if (landmarkSight(sensor, bvh, pose, l, {}, &px) == Sight::kVisible)
        exact.push_back({px, l.position});
    }
    ASSERT_EQ(int(exact.size()), row.visible);
    Eigen::Matrix2d sum = Eigen::Matrix2d::Zero();
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      std::vector<Correspondence> noisy = exact;
      for (Correspondence& c : noisy) c.pixel += Vec2<double>(noise(rng), noise(rng));
      const PoseSolution s = solver.solve(noisy, pose);
      ASSERT_TRUE(s.valid);
      const Eigen::Vector2d d = (s.pose.t - pose.t).head<2>();
      sum += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(sum / trials);
    const double empirical = std::sqrt(eig.eigenvalues()[1]);
    EXPECT_NEAR(empirical / row.sigmaMm, 1.0, 0.15)
        << "at " << row.x << ", " << row.y << ": predicted " << row.sigmaMm << " mm, noisy solves "
        << empirical << " mm";
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(CliCoverage, BadInputIsOneLineAndWritesNothing) {
  const std::string dir = tempDir("bad");
  const std::string base = "map coverage --sensor " + kSensor + " --map board/maps/tape-room ";
  struct Case {
    std::string args, says;
  } cases[] = {
      {base + "-o " + dir + "/cov.jpg", "must name a .png file"},
      {base + "-o " + dir + "/cov.png --step 5", "--step"},
      {base + "-o " + dir + "/cov.png --pixel-sigma nan", "--pixel-sigma"},
      {"map coverage --sensor " + kSensor + " --map " + dir + "/none -o " + dir + "/cov.png",
       dir + "/none"},
      {"map coverage --sensor " + dir + "/none.toml --map board/maps/tape-room -o " + dir +
           "/cov.png",
       "none.toml"},
  };
  for (const Case& c : cases) {
    const test::CommandResult r = runTool(SYCLOP_CLI, c.args);
    EXPECT_NE(r.exitCode, 0) << c.args;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

}  // namespace
}  // namespace syclop
