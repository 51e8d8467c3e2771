// Sub-pixel refinement of X-corners: the point where two dark and two light quadrants meet
// (a landmark target's centre, a calibration checker's corner).
#pragma once

#include <optional>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/types.hpp"

namespace syclop {

struct XCornerOptions {
  int radius = 5;           // half-size of the square window, pixels, 2..10
  double smoothing = 1.0;   // sigma of the Gaussian pre-smoothing, pixels, 0.5..3
  int maxIterations = 30;   // Gauss-Newton steps
  double tolerance = 1e-4;  // px: stop when a step is smaller
};

struct XCorner {
  Vec2<double> position;  // pixels, image frame (SPEC §2 convention)
  // Root-mean-square gradient, grey levels per pixel, across the weaker of the two edge
  // directions in the window: near 0 for a single straight edge or a flat patch.
  double contrast = 0;
  // The smoothed intensity has a saddle (Hessian determinant < 0) there: true for an X-corner,
  // false for a blob, whose centre is point-symmetric too.
  bool saddle = false;
  int iterations = 0;
};

// Finds the centre of point symmetry of the window around `guess`: the q minimising
// sum w(x) (J(q + x) - J(q - x))^2 over the window's offsets x, J the image smoothed by a
// Gaussian of sigma `smoothing`, w a Gaussian of sigma radius/2; Gauss-Newton, a few
// iterations. An X-junction (and a whole 2 x 2 target) is point-symmetric about its centre
// under any smooth mapping to first order, whatever the angle between its edges, so the
// estimate has no bias from the sensor's anisotropy; J is evaluated at the continuous points
// q + x directly (no interpolation of a smoothed grid), which leaves only what sampling sharp
// edges on pixels costs: about 0.01 px RMS, 0.04 px worst. Uses no heap.
// Returns std::nullopt when the window leaves the image, when it holds fewer than two edge
// directions (contrast below 1 grey level per pixel), or when the estimate wanders farther than
// `radius` from `guess`.
std::optional<XCorner> refineXCorner(const ImageView& image, const Vec2<double>& guess,
                                     const XCornerOptions& o = {});

}  // namespace syclop
