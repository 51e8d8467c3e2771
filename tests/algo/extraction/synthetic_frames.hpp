// Synthetic frames for the extraction tests: anti-aliased, blurred shade images of X-corners and
// of other motifs, turned into 8-bit frames through a photometric mapping and noise.
#pragma once

#include <functional>
#include <random>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/extraction/landmark_extractor.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop::test {

inline constexpr int kFrameWidth = 768;
inline constexpr int kFrameHeight = 576;

// `shade` (0 = dark .. 1 = bright, as a function of the pixel position) rendered with 64 samples
// per pixel, then a Gaussian blur of `blur` px: one value per pixel, row by row.
std::vector<float> renderShade(const std::function<float(double, double)>& shade, double blur);

// The grey level (before noise and rounding) of shade s at pixel (i, j).
using Photometry = std::function<double(double s, int i, int j)>;

// The frame: grey(shade) plus Gaussian noise of sigma `noise` grey levels, rounded, clipped to
// 0 .. 255.
Image toFrame(const std::vector<float>& shade, const Photometry& grey, double noise,
              unsigned seed = 1);

// The extraction tests' usual frame: dark 25, bright 230.
Image render(const std::function<float(double, double)>& shade, double blur, double noise,
             unsigned seed = 1);

// A 2 x 2 checker target centred at c whose two edge lines have directions a1, a2 (radians),
// extending `size` and `size2` px along them from the centre, on a bright background.
struct XCorner {
  double cu, cv, a1, a2, size, size2;  // size2: extent along the second line, px
  // 1 bright, 0 dark, -1 outside the target.
  float shade(double u, double v) const;
};

// Random X-corners on a ring about the image centre, at sub-pixel positions, shaped as the
// mirror images a checker target: one edge nearly radial and long (20..50 px), the other 40..90
// degrees off it and short (7..12 px along it), since azimuth gets far fewer pixels than
// elevation.
std::vector<XCorner> randomCorners(std::mt19937& rng, int n);

// The shade of a frame holding the corners cs on a bright background.
float shadeOf(const std::vector<XCorner>& cs, double u, double v);

// Motifs that are not X-corners, on a ring about the image centre: discs, squares (L-corners),
// triangles, bars, T-junctions, rings.
float otherMotifs(double u, double v);

// Matches each true corner to the nearest extracted point; returns the errors (px), -1 if none
// within 2 px.
std::vector<double> errors(const std::vector<XCorner>& cs, const std::vector<ImagePoint>& pts);

// The default sensor (768 x 576).
const SensorModel<double>& sensor();

// Every point the extractor finds in img (up to 64).
std::vector<ImagePoint> extractAll(LandmarkExtractor& ex, const Image& img);

}  // namespace syclop::test
