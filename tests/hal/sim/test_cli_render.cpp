// `syclop render` end to end: it writes a PNG and a PGM a person and the project's image I/O can
// open, with the same pixels, and refuses bad input with one line on stderr and exit code 1.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "syclop/formats/image_io.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

struct CliResult {
  int exit = -1;
  std::string err;
};

// Runs the CLI with arguments (already shell-quoted where needed), capturing stderr.
CliResult run(const std::string& args) {
  const std::string errFile =
      (fs::temp_directory_path() / ("syclop_cli_" + std::to_string(::getpid()) + ".err")).string();
  const std::string cmd = std::string(SYCLOP_CLI) + " " + args + " 2>" + errFile;
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(errFile);
  std::ostringstream s;
  s << in.rdbuf();
  r.err = s.str();
  fs::remove(errFile);
  return r;
}

const std::string kSensor = SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml";
const std::string kMap = SYCLOP_SOURCE_DIR "/board/maps/paper-lab";
const std::string kPose = "953.51,901.37,513.9,0,0,106";  // Table 4, position 1

std::string tempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("syclop_cli_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// Property: a frame of paper-lab is written as PNG and as PGM with identical pixels; the mirror
// disc holds both black motifs and white, the housing around it is black.
TEST(CliRender, WritesPngAndPgmOfTheSameFrame) {
  const std::string png = tempPath("f.png");
  const std::string pgm = tempPath("f.pgm");
  const std::string common = "render --sensor " + kSensor + " --map " + kMap + " --pose " + kPose +
                             " --supersample 2 --blur 0.7 --noise 2 --seed 1";
  CliResult r = run(common + " -o " + png + " --threads 2");
  ASSERT_EQ(r.exit, 0) << r.err;
  r = run(common + " -o " + pgm + " --threads 1");
  ASSERT_EQ(r.exit, 0) << r.err;
  const auto a = readImage(png);
  const auto b = readImage(pgm);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_EQ(a->width(), 768);
  ASSERT_EQ(a->height(), 576);
  EXPECT_TRUE(std::equal(a->data(), a->data() + 768 * 576, b->data()));
  int dark = 0;
  int light = 0;
  for (int j = 150; j < 430; ++j)
    for (int i = 250; i < 520; ++i) dark += a->at(i, j)<40, light += a->at(i, j)> 180;
  EXPECT_GT(dark, 5000);
  EXPECT_GT(light, 20000);
  EXPECT_LT(a->at(5, 5), 10);
  fs::remove(png), fs::remove(pgm);
}

// Property: bad input is refused before anything is written: one line naming the file or the
// option, exit code 1 (CLI11's own usage errors exit non-zero too).
TEST(CliRender, RefusesBadInputWithOneLine) {
  const std::string out = tempPath("never.png");
  const std::string base = "render --sensor " + kSensor + " --pose " + kPose + " -o " + out;
  CliResult r = run(base + " --map /nonexistent");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err,
            "syclop: /nonexistent/scene.obj: cannot open scene file (No such file or directory)\n");
  r = run(base + " --map " + kMap + " --supersample 0");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err, "syclop: --supersample: must be 1..16\n");
  r = run(base + " --map " + kMap + " --noise -1");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err, "syclop: --noise: must be 0..100 grey levels\n");
  r = run("render --sensor " + kSensor + " --map " + kMap + " --pose 1,2,3 -o " + out);
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err,
            "syclop: --pose '1,2,3': expected 6 numbers, got 3 (expected X,Y,Z,RX,RY,RZ in mm and "
            "degrees)\n");
  const std::string jpg = tempPath("f.jpg");
  r = run("render --sensor " + kSensor + " --map " + kMap + " --pose " + kPose +
          " --supersample 1 -o " + jpg);
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err,
            "syclop: " + jpg + ": unknown image format (the name must end in .pgm or .png)\n");
  EXPECT_NE(run(base + " --map " + kMap + " --exact --virtual").exit, 0);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(jpg));
}

// Property: `--camera` takes a built-in profile or a file, and options given on the command line
// override it: a file with gain 1 overridden by --gain 0.45 --black-level 12 renders the same
// bytes as the file saying gain 0.45 and black_level 12; the profile's frame differs from both.
TEST(CliRender, CommandLineOptionsOverrideTheCamera) {
  const std::string fileA = tempPath("a.toml");
  const std::string fileB = tempPath("b.toml");
  std::ofstream(fileA) << "gain = 1\nblack_level = 3\ngamma = 0.5\nnoise = 2\n";
  std::ofstream(fileB) << "gain = 0.45\nblack_level = 12\ngamma = 0.5\nnoise = 2\n";
  const std::string common = "render --sensor " + kSensor + " --map " + kMap + " --pose " + kPose +
                             " --supersample 1 --threads 2 --seed 4";
  const std::string a = tempPath("a.pgm");
  const std::string b = tempPath("b.pgm");
  const std::string p = tempPath("p.pgm");
  CliResult r = run(common + " --camera " + fileA + " --gain 0.45 --black-level 12 -o " + a);
  ASSERT_EQ(r.exit, 0) << r.err;
  r = run(common + " --camera " + fileB + " -o " + b);
  ASSERT_EQ(r.exit, 0) << r.err;
  r = run(common + " --camera pal-ccd-dim -o " + p);
  ASSERT_EQ(r.exit, 0) << r.err;
  const auto ia = readImage(a);
  const auto ib = readImage(b);
  const auto ip = readImage(p);
  ASSERT_TRUE(ia && ib && ip);
  EXPECT_TRUE(std::equal(ia->data(), ia->data() + 768 * 576, ib->data()));
  EXPECT_FALSE(std::equal(ia->data(), ia->data() + 768 * 576, ip->data()));
  for (const std::string& f : {fileA, fileB, a, b, p}) fs::remove(f);
}

// Property: a bad camera, velocity or camera option is refused in one line before anything is
// written.
TEST(CliRender, RefusesBadCameraInputWithOneLine) {
  const std::string out = tempPath("never.pgm");
  const std::string file = tempPath("bad.toml");
  const std::string base =
      "render --sensor " + kSensor + " --map " + kMap + " --pose " + kPose + " -o " + out;
  CliResult r = run(base + " --camera pal-cdd");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err,
            "syclop: --camera: no built-in profile 'pal-cdd' (profiles: pal-ccd, pal-ccd-dim; a "
            "camera file is named by a path with '/' or ending in .toml)\n");
  std::ofstream(file) << "gain = 0.5\nshot_noise = -2\n";
  r = run(base + " --camera " + file);
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err, "syclop: " + file +
                       ":2: key 'shot_noise' = -2: must be 0 (none) or 0.1..10000 electrons per "
                       "grey level\n");
  r = run(base + " --camera pal-ccd --gamma 7");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err, "syclop: --gamma: must be 0.2..5\n");
  r = run(base + " --velocity 1,2");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err,
            "syclop: --velocity '1,2': expected 3 numbers, got 2 (expected VX,VY,VZ in mm/s, "
            "world frame)\n");
  r = run(base + " --angular-velocity 0,0,800");
  EXPECT_EQ(r.exit, 1);
  EXPECT_EQ(r.err, "syclop: --angular-velocity: each component must be -720..720 deg/s\n");
  EXPECT_FALSE(fs::exists(out));
  fs::remove(file);
}

}  // namespace
}  // namespace syclop
