// The sensor's response (sensor_response.hpp) checked against its definition on synthetic
// irradiance: exact grey levels for gain, black level, saturation and gamma; the measured
// variance of photon and read noise; the defaults leave today's frames unchanged.
#include <gtest/gtest.h>

#include <cmath>

#include "syclop/algo/simulator/sensor_response.hpp"

namespace syclop {
namespace {

GreyImage flat(int width, int height, float level) {
  return {width, height, std::vector<float>(size_t(width) * size_t(height), level)};
}

// Mean and variance of an image's grey levels.
std::pair<double, double> moments(const Image& img) {
  const size_t n = size_t(img.width()) * size_t(img.height());
  double s = 0;
  double s2 = 0;
  for (size_t k = 0; k < n; ++k) s += img.data()[k], s2 += double(img.data()[k]) * img.data()[k];
  const double mean = s / double(n);
  return {mean, s2 / double(n) - mean * mean};
}

// Property: without noise each pixel is round(255 (clamp(gain x + black, 0, white) / 255)^gamma),
// here with gain 0.5, black level 10, white level 200, gamma 0.5, from 0 to beyond saturation.
TEST(SensorResponse, GainBlackSaturationGammaGiveTheDefinedGreyLevels) {
  const std::vector<float> in = {0, 1, 20, 63.5, 100, 255, 379, 380, 381, 600};
  GreyImage g{int(in.size()), 1, in};
  RenderOptions o;
  o.gain = 0.5;
  o.blackLevel = 10;
  o.whiteLevel = 200;
  o.gamma = 0.5;
  const Image out = applySensorResponse(g, o);
  for (size_t k = 0; k < in.size(); ++k) {
    const double linear = std::clamp(0.5 * in[k] + 10, 0.0, 200.0);
    const double expected = std::floor(255 * std::sqrt(linear / 255) + 0.5);
    EXPECT_EQ(out.at(int(k), 0), expected) << "irradiance " << in[k];
  }
  EXPECT_EQ(out.at(0, 0), 50);   // black level alone: 255 sqrt(10/255) = 50.5 -> 50
  EXPECT_EQ(out.at(9, 0), 226);  // saturated: 255 sqrt(200/255) = 225.8
  // Gamma 1/2.2, the camera's encoding, on a dark grey: 255 (0.2)^(1/2.2) = 122.7.
  o = RenderOptions{};
  o.gamma = 1 / 2.2;
  EXPECT_EQ(applySensorResponse(GreyImage{1, 1, {51.0f}}, o).at(0, 0), 123);
}

// Property: with every option at its default a pixel is its irradiance rounded and clamped to
// 0..255, the quantisation the recorded frames were made with.
TEST(SensorResponse, DefaultsOnlyQuantise) {
  const std::vector<float> in = {-3, 0, 0.49f, 0.5f, 10.2f, 127.5f, 254.6f, 255, 300};
  const Image out = applySensorResponse(GreyImage{int(in.size()), 1, in}, RenderOptions{});
  for (size_t k = 0; k < in.size(); ++k)
    EXPECT_EQ(out.at(int(k), 0), std::clamp(std::floor(double(in[k]) + 0.5), 0.0, 255.0));
}

// Property: photon noise has variance signal / (electrons per grey level), so it grows
// linearly with the signal; measured at four levels over 256 x 256 pixels, within 10 % (after
// removing quantisation's 1/12), with a zero mean.
TEST(SensorResponse, ShotNoiseVarianceGrowsLinearlyWithTheSignal) {
  RenderOptions o;
  o.shotNoise = 2;
  o.seed = 7;
  for (float level : {12.0f, 25.0f, 50.0f, 100.0f, 200.0f}) {
    const auto [mean, var] = moments(applySensorResponse(flat(256, 256, level), o));
    const double expected = level / o.shotNoise;
    std::printf("shot noise at %5.1f: mean %.3f, variance %.3f (expected %.3f)\n", level, mean,
                var - 1.0 / 12, expected);
    EXPECT_NEAR(var - 1.0 / 12, expected, 0.1 * expected) << "level " << level;
    EXPECT_NEAR(mean, level, 0.05) << "level " << level;
  }
  // The gain scales the light before the photons are counted: half the light, half the
  // variance (the dim frame's noise).
  o.gain = 0.5;
  const auto [mean, var] = moments(applySensorResponse(flat(256, 256, 200), o));
  EXPECT_NEAR(mean, 100, 0.05);
  EXPECT_NEAR(var - 1.0 / 12, 50, 5);
}

// Property: read noise has the requested sigma, and photon and read noise are independent
// streams: their variances add.
TEST(SensorResponse, ReadNoiseHasItsSigmaAndAddsToShotNoise) {
  RenderOptions o;
  o.noiseSigma = 2.5;
  o.seed = 3;
  const auto [mean, var] = moments(applySensorResponse(flat(256, 256, 100), o));
  std::printf("read noise: sd %.4f (expected 2.5)\n", std::sqrt(var - 1.0 / 12));
  EXPECT_NEAR(std::sqrt(var - 1.0 / 12), 2.5, 0.25);
  EXPECT_NEAR(mean, 100, 0.05);
  o.shotNoise = 10;
  const auto [mean2, var2] = moments(applySensorResponse(flat(256, 256, 100), o));
  EXPECT_NEAR(var2 - 1.0 / 12, 6.25 + 10, 0.1 * 16.25);
  EXPECT_NEAR(mean2, 100, 0.05);
}

// Property: the noise is a function of (seed, pixel): the same seed gives the same image, an
// other seed another one.
TEST(SensorResponse, NoiseFollowsTheSeed) {
  RenderOptions o;
  o.noiseSigma = 2;
  o.shotNoise = 5;
  o.seed = 11;
  const GreyImage g = flat(64, 64, 80);
  const Image a = applySensorResponse(g, o);
  const Image b = applySensorResponse(g, o);
  o.seed = 12;
  const Image c = applySensorResponse(g, o);
  const size_t n = 64 * 64;
  EXPECT_TRUE(std::equal(a.data(), a.data() + n, b.data()));
  EXPECT_FALSE(std::equal(a.data(), a.data() + n, c.data()));
}

}  // namespace
}  // namespace syclop
