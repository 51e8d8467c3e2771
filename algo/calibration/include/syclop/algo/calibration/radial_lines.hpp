// Radial lines of the calibration image (paper §3.2): the box's vertical edges, which project as
// straight lines through the image centre, found by a simplified Hough transform over the angle
// about that centre.
#pragma once

#include <span>
#include <vector>

#include "syclop/algo/calibration/deriche_edges.hpp"

namespace syclop {

struct RadialLineOptions {
  // annulus about the centre used, pixels
  double minRadius = 60;
  double maxRadius = 300;
  // An edge point is a radial-line candidate when its gradient is within this of perpendicular
  // to the direction from the centre.
  double normalToleranceDeg = 12;
  double binDeg = 0.1;            // Hough accumulator bin
  double minSeparationDeg = 1.2;  // two lines are at least this far apart in angle
  int minPoints = 24;             // edge points on a line
  double minLengthPx = 40;        // radial extent of those points
  double gatePx = 1.5;            // distance from a line of the points that belong to it
  int centreIterations = 6;       // reweighted least-squares passes for the centre
};

// A fitted line, pixels, image frame.
struct RadialLine {
  Vec2<double> point;      // the point of the line nearest the centre
  Vec2<double> direction;  // unit, pointing away from the centre
  double angle = 0;        // atan2 of `direction`, radians in (-pi, pi]
  // radial extent of its points, pixels from the centre
  double rMin = 0;
  double rMax = 0;
  double rmsPx = 0;  // of its points' distances to it
  int points = 0;

  double distance(const Vec2<double>& p) const {
    const Vec2<double> d = p - point;
    return std::abs(d.x() * direction.y() - d.y() * direction.x());
  }
};

struct RadialLines {
  // Where the lines meet: the point minimising the squared distances to the tangent lines of all
  // candidate edge points (a line through p perpendicular to the gradient n is
  // n . (c - p) = 0), by reweighted least squares. With the camera centre off the cone axis
  // the lines do not quite meet in one point; this is their best concurrency point.
  Vec2<double> centre = Vec2<double>::Zero();
  std::vector<RadialLine> lines;  // sorted by angle
  std::vector<int> lineOf;        // per input edge point: index into `lines`, or -1
};

// Estimates the centre from `centreGuess` (pixels; within ~20 px), then finds the lines.
RadialLines findRadialLines(std::span<const EdgePoint> edges, const Vec2<double>& centreGuess,
                            const RadialLineOptions& options = {});

}  // namespace syclop
