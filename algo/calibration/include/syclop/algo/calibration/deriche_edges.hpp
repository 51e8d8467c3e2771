// Canny-Deriche edge detection (calibration, paper §3.2): Deriche's recursive smoothing and
// derivative filters, non-maximum suppression, hysteresis, sub-pixel edge positions.
#pragma once

#include <cstdint>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/types.hpp"

namespace syclop {

struct EdgeOptions {
  // Deriche's alpha, 1/pixels: the filters' impulse responses fall off as exp(-alpha |x|), so a
  // larger alpha smooths less (the smoothing filter's standard deviation is 2 / alpha).
  double alpha = 2.5;
  // Hysteresis on the gradient magnitude, grey levels per pixel (the derivative filter is
  // normalised to return the slope of a ramp): edges start at `high` and continue down to `low`.
  double lowThreshold = 4;
  double highThreshold = 10;
};

// One edge point: the sub-pixel position of the gradient maximum across the edge.
struct EdgePoint {
  Vec2<double> position;  // pixels, image frame (SPEC §2)
  Vec2<double> normal;    // unit gradient direction, from dark to light
  double magnitude = 0;   // grey levels per pixel
  // the pixel it was found at
  int i = 0;
  int j = 0;
};

// The gradient of the Deriche-smoothed image, row-major, grey levels per pixel.
struct GradientImage {
  int width = 0;
  int height = 0;
  std::vector<float> gx, gy;
};

// gx = Dx(Sy(I)), gy = Sx(Dy(I)): Deriche's derivative filter along one axis and his smoothing
// filter along the other, each run as a causal plus an anticausal second-order recursion, with
// the image extended by its border values.
GradientImage dericheGradient(const ImageView& image, double alpha);

// The edge points of an image: local maxima of the gradient magnitude along the gradient's
// dominant axis (Devernay's variant of Canny's non-maximum suppression, whose parabolic
// interpolation along that axis is unbiased for straight edges at any angle), kept by
// hysteresis over 8-connected maxima. Edge points in the outermost 2 pixels are dropped.
std::vector<EdgePoint> detectEdges(const ImageView& image, const EdgeOptions& options = {});

}  // namespace syclop
