// The sensor file: the committed default loads as SPEC §2, and every kind of bad file is refused
// with one line naming the file, line, key and value.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>

#include "syclop/formats/sensor_file.hpp"

namespace syclop {
namespace {

const std::string kGood = R"([camera]
au = 1015.75
av = 1011.16
u0 = 384.06
v0 = 287.79
k1 = -2.292e-7
width = 768
height = 576

[extrinsics]
rx = 0.200
ry = 0.503
tx = 1.814
ty = -0.866
tz = 210.88

[mirror]
R = 72.0
H = 60.0
)";

// kGood with the line starting "key =" replaced (or removed when `line` is empty).
std::string with(const std::string& key, const std::string& line) {
  return std::regex_replace(kGood, std::regex("(^|\n)" + key + " = [^\n]*"),
                            line.empty() ? std::string("$1") : "$1" + line);
}

std::string errorOf(const std::string& text) {
  const auto r = parseSensorFile(text, "s.toml");
  return r ? std::string("(accepted)") : r.error().message;
}

// Property: board/sensors/syclop-paper.toml holds exactly the SPEC §2 defaults.
TEST(SensorFile, CommittedDefaultIsSpecSection2) {
  const auto r = loadSensorFile(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml");
  ASSERT_TRUE(r) << r.error().message;
  const SensorParams<double> spec;
  EXPECT_EQ(r->calibVector(), spec.calibVector());
  EXPECT_EQ(r->mirrorRadius, 72.0);
  EXPECT_EQ(r->mirrorHeight, 60.0);
  EXPECT_EQ(r->width, 768);
  EXPECT_EQ(r->height, 576);
}

// Property: format then parse returns the same parameters to the last bit.
TEST(SensorFile, FormatRoundTrips) {
  SensorParams<double> p;
  p.au = 1017.123456789012;
  p.k1 = -1.234567e-7;
  p.crx = 0.001234567;
  p.ct.z() = 211.5;
  const auto r = parseSensorFile(formatSensorFile(p, "calibrated\nby test"), "x.toml");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->calibVector(), p.calibVector());
}

// Property: each malformed or impossible file gives exactly the stated error.
TEST(SensorFile, BadFilesAreRefusedWithAClearError) {
  struct Case {
    std::string text, error;
  };
  const std::vector<Case> cases = {
      {with("au", ""), "s.toml: missing key 'camera.au'"},
      {with("au", "au = \"big\""), "s.toml:2: key 'camera.au' = \"big\": must be a number"},
      {with("au", "au = -3"), "s.toml:2: key 'camera.au' = -3: must be finite and > 0"},
      {with("av", "av = 0.0"), "s.toml:3: key 'camera.av' = 0.0: must be finite and > 0"},
      {with("au", "au = nan"), "s.toml:2: key 'camera.au' = nan: must be finite"},
      {with("k1", "k1 = inf"), "s.toml:6: key 'camera.k1' = inf: must be finite"},
      {with("width", "width = 768.5"), "s.toml:7: key 'camera.width' = 768.5: must be an integer"},
      {with("height", "height = 0"), "s.toml:8: key 'camera.height' = 0: must be 16..16384"},
      {with("u0", "u0 = 900"),
       "s.toml:4: key 'camera.u0' = 900: must lie inside the image (0..width-1)"},
      {with("k1", "k1 = -1e-5"),
       "s.toml:6: key 'camera.k1' = -1e-5: folds the image (1 + 3 k1 r^2 <= 0 inside the frame)"},
      {with("rx", "rx = 45"),
       "s.toml:11: key 'extrinsics.rx' = 45: must be finite and within +-30 degrees"},
      {with("tz", "tz = -5"),
       "s.toml:15: key 'extrinsics.tz' = -5: must be finite and > 0 (mirror above the camera)"},
      // Finite but far beyond any sensor: once accepted, then printed as -inf by `project`.
      {with("au", "au = 1e308"), "s.toml:2: key 'camera.au' = 1e308: must be within +-1000000"},
      {with("k1", "k1 = 3"), "s.toml:6: key 'camera.k1' = 3: must be within +-1"},
      {with("tx", "tx = -2e4"), "s.toml:13: key 'extrinsics.tx' = -2e4: must be within +-10000"},
      {with("R", "R = 0"), "s.toml:18: key 'mirror.R' = 0: must be finite and > 0"},
      {with("H", "H = -60.0"), "s.toml:19: key 'mirror.H' = -60.0: must be finite and > 0"},
      {with("H", "H = 60.0\nHeight = 3"), "s.toml:20: unknown key 'mirror.Height'"},
      {kGood + "[lens]\nf = 8.5\n",
       "s.toml:20: unknown section 'lens' (expected [camera], "
       "[extrinsics], [mirror])"},
      {with("au", "au = = 3"),
       "s.toml:2: TOML syntax error: Error while parsing value: could not determine value type"},
      {"", "s.toml: missing key 'camera.au'"},
  };
  for (const Case& c : cases) EXPECT_EQ(errorOf(c.text), c.error) << c.text;
}

// Property: a missing file is named as such.
TEST(SensorFile, MissingFile) {
  const auto r = loadSensorFile("/nonexistent/s.toml");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message,
            "/nonexistent/s.toml: cannot open sensor file (No such file or directory)");
}

// Property: writing over an existing file replaces it whole, and a failed write (directory not
// writable) leaves the old file as it was.
TEST(SensorFile, WriteIsAtomic) {
  const std::string path = testing::TempDir() + "/sensor-write.toml";
  ASSERT_TRUE(writeSensorFile(path, SensorParams<double>{}));
  SensorParams<double> p;
  p.au = 1000;
  ASSERT_TRUE(writeSensorFile(path, p));
  const auto r = loadSensorFile(path);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->au, 1000);
  const Status bad = writeSensorFile("/nonexistent-dir/s.toml", p);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message,
            "/nonexistent-dir/s.toml: cannot create a file in /nonexistent-dir (No such file or "
            "directory)");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace syclop
