// `syclop calibrate` as a technician runs it: rendered box images in, a sensor file, a table, a
// report and a JSON summary out; unusable images named and skipped; none usable is an error.
// Also `syclop render` of the calib-box map gives images the calibration accepts.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../../app/run_command.hpp"
#include "calib_fixture.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop {
namespace {

const std::string kCli = SYCLOP_CLI;
const std::string kArgs =
    "calibrate --pattern board/maps/calib-box/pattern.toml "
    "--nominal board/sensors/syclop-paper.toml ";

std::string tempBase() {
  return testing::TempDir() + "/syclop-calib-" + std::to_string(getpid());
}

std::string lastLine(const std::string& s) {
  std::istringstream in(s);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// A number after "key": in a one-line JSON object.
double jsonNumber(const std::string& json, const std::string& key) {
  const size_t p = json.find("\"" + key + "\":");
  return p == std::string::npos ? NAN : std::atof(json.c_str() + p + key.size() + 3);
}

// Property: five good images and a blank one: the blank one is named and skipped, the sensor
// file written is the true sensor within the targets, the output explains itself (see
// below), the last line is the JSON summary {"rms_px", "images", "points"}, and the report holds
// a readable overlay per image and the residual plots.
TEST(CliCalibrate, CalibratesFromImageFiles) {
  const std::string dir = tempBase();
  std::string files;
  for (int k = 0; k < test::kCalibImages; ++k) {
    const std::string f = dir + "-img" + std::to_string(k) + ".png";
    ASSERT_TRUE(writeImage(f, test::trueImage(k)));
    files += f + " ";
  }
  const std::string blank = dir + "-blank.png";
  ASSERT_TRUE(writeImage(blank, Image(768, 576, 0)));
  const std::string out = dir + "-sensor.toml";
  const std::string report = dir + "-report";
  const test::CommandResult r =
      test::runTool(kCli, kArgs + files + blank + " -o " + out + " --report " + report);
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  EXPECT_NE(r.err.find(blank), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("skipped"), std::string::npos) << r.err;
  // The table (with the Table 2 columns), the 11th parameter's absence explained, the worst
  // residuals, the output's choice justified, and (this sensor's sigma(v0) being 0.28 px) the
  // advice to take more images.
  for (const char* text :
       {"ctz", "image SD", "mean s.e.", "not observable (the mirror is a solid of revolution)",
        "worst residuals:", "output: the joint solution", "not the image mean", "grab more images"})
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  const std::string json = lastLine(r.out);
  EXPECT_EQ(json.front(), '{') << json;
  EXPECT_NO_THROW((void)nlohmann::json::parse(json)) << json;  // strict JSON
  EXPECT_EQ(jsonNumber(json, "images"), 5) << json;
  EXPECT_LE(jsonNumber(json, "rms_px"), 0.15) << json;   // the target
  EXPECT_LE(jsonNumber(json, "rms_px"), 0.032) << json;  // 2x the measured 0.0157 px
  EXPECT_GE(jsonNumber(json, "points"), 1700) << json;

  // The targets here; CalibrationAccuracy holds every parameter to twice its error.
  const auto s = loadSensorFile(out);
  ASSERT_TRUE(s) << s.error().message;
  const SensorParams<double>& t = test::trueSensor();
  EXPECT_LT(std::abs(s->au / t.au - 1), 0.002);
  EXPECT_LT(std::abs(s->av / t.av - 1), 0.002);
  EXPECT_LT(std::abs(s->u0 - t.u0), 0.5);
  EXPECT_LT(std::abs(s->v0 - t.v0), 0.5);
  EXPECT_LT(std::abs(s->ct.z() - t.ct.z()), 1.0);
  EXPECT_LT(std::abs(radToDeg(s->crx - t.crx)), 0.05);
  EXPECT_LT(std::abs(radToDeg(s->cry - t.cry)), 0.05);

  for (int k = 0; k < test::kCalibImages; ++k) {
    const std::string overlay = report + "/" + "syclop-calib-" + std::to_string(getpid()) + "-img" +
                                std::to_string(k) + "-overlay";
    const auto img = readImage(overlay + ".png");
    ASSERT_TRUE(img) << img.error().message;
    EXPECT_EQ(img->width(), 2 * 768);  // drawn twice the image size
    EXPECT_NE(test::slurp(overlay + ".svg").find("<svg"), std::string::npos);
    std::remove((overlay + ".png").c_str());
    std::remove((overlay + ".svg").c_str());
  }
  for (const std::string chart : {"residuals", "residual-norm"}) {
    const auto plot = readImage(report + "/" + chart + ".png");
    ASSERT_TRUE(plot) << chart << ": " << plot.error().message;
    EXPECT_GT(plot->width(), 600);
    EXPECT_NE(test::slurp(report + "/" + chart + ".svg").find("<svg"), std::string::npos);
    std::remove((report + "/" + chart + ".png").c_str());
    std::remove((report + "/" + chart + ".svg").c_str());
  }
  rmdir(report.c_str());
  for (int k = 0; k < test::kCalibImages; ++k)
    std::remove((dir + "-img" + std::to_string(k) + ".png").c_str());
  std::remove(blank.c_str());
  std::remove(out.c_str());
}

// Property: when no image shows the pattern the command fails (exit 1), names the images and
// writes no sensor file; a missing pattern file is named.
TEST(CliCalibrate, NoUsableImageFails) {
  const std::string dir = tempBase();
  const std::string blank = dir + "-only-blank.png";
  const std::string out = dir + "-none.toml";
  ASSERT_TRUE(writeImage(blank, Image(768, 576, 0)));
  test::CommandResult r = test::runTool(kCli, kArgs + blank + " -o " + out);
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find(blank), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no usable calibration image"), std::string::npos) << r.err;
  EXPECT_NE(access(out.c_str(), F_OK), 0);
  r = test::runTool(kCli,
                    "calibrate --pattern no/such/pattern.toml --nominal "
                    "board/sensors/syclop-paper.toml " +
                        blank + " -o " + out);
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("no/such/pattern.toml"), std::string::npos) << r.err;
  std::remove(blank.c_str());
}

// Property: `syclop render` of the calib-box map at a sensor pose gives the pattern image (the
// paper's Figure 5): calibrating the nominal sensor from that one image gives it back.
TEST(CliCalibrate, RenderedPatternImageCalibrates) {
  const std::string dir = tempBase();
  const std::string img = dir + "-figure5.png";
  const std::string out = dir + "-figure5.toml";
  test::CommandResult r =
      test::runTool(kCli,
                    "render --sensor board/sensors/syclop-paper.toml --map board/maps/calib-box "
                    "--pose 0,0,0,0,0,0 --blur 0.7 --noise 2 --threads 2 -o " +
                        img);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  r = test::runTool(kCli, kArgs + img + " -o " + out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto s = loadSensorFile(out);
  ASSERT_TRUE(s);
  const SensorParams<double>& n = test::nominalSensor();
  EXPECT_LT(std::abs(s->au / n.au - 1), 0.002);
  EXPECT_LT(std::abs(s->u0 - n.u0), 1.0);
  EXPECT_LT(std::abs(s->ct.z() - n.ct.z()), 1.0);
  EXPECT_LE(jsonNumber(lastLine(r.out), "rms_px"), 0.15);
  std::remove(img.c_str());
  std::remove(out.c_str());
}

}  // namespace
}  // namespace syclop
