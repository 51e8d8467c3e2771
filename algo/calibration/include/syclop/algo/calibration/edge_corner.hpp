// Sub-pixel intersection of two edges from their edge points near a corner (calibration points,
// paper §3.2): each edge is fitted locally on both sides of the corner and the fits intersected.
#pragma once

#include <limits>
#include <optional>
#include <span>

#include "syclop/algo/calibration/deriche_edges.hpp"

namespace syclop {

struct EdgeCornerOptions {
  // Edge points closer to the corner than this (along their edge) are left out: there the two
  // edges' responses mix and non-maximum suppression gives no clean position.
  double exclusionPx = 2.0;
  double gatePx = 0.8;  // after the first fit, points farther than this from it are dropped
  int minPointsPerSide = 3;
  bool quadratic = true;  // fit each edge with a parabola (else a straight line)
  int iterations = 2;     // re-centrings of the windows on the new estimate
};

// One edge through the corner: candidate points (already selected as belonging to it, e.g. by
// distance to a global fit and by gradient direction), its unit tangent at the corner and the
// half-length of the window used on each side, pixels.
struct EdgeNearCorner {
  std::span<const EdgePoint> points;
  Vec2<double> tangent;
  double halfWindow = 5;
  // Known curvature (1/pixels, positive towards the normal perp(tangent)) from a global fit of
  // the edge; NaN to fit it locally (when `quadratic`) or take it as 0.
  double curvature = std::numeric_limits<double>::quiet_NaN();
};

struct EdgeCorner {
  Vec2<double> position;  // pixels, image frame
  int pointsA = 0;
  int pointsB = 0;
  // of the local fits, pixels
  double rmsA = 0;
  double rmsB = 0;
};

// The corner near `guess` where edges a and b cross. Each edge is fitted in a frame aligned with
// its tangent, h = c0 + c1 s (+ c2 s^2), with s the distance along the edge from the corner,
// over exclusionPx <= |s| <= halfWindow. Taking the same window on both sides matters: an
// X-junction is point-symmetric, so the edge-position biases its blur causes near the junction
// are opposite on the two sides and cancel in the fit's value at s = 0. std::nullopt when a
// side has fewer than minPointsPerSide points or the fits do not cross near the guess.
std::optional<EdgeCorner> intersectEdges(const EdgeNearCorner& a, const EdgeNearCorner& b,
                                         const Vec2<double>& guess,
                                         const EdgeCornerOptions& options = {});

}  // namespace syclop
