// Calibration points of one calibration-box image (paper §3.2, SPEC §6): edges, radial lines,
// curves fitted with conics, their intersections refined to sub-pixel and identified with the
// box's 3-D corners through the reference mark.
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/calibration/calib_pattern.hpp"
#include "syclop/algo/calibration/conic.hpp"
#include "syclop/algo/calibration/deriche_edges.hpp"
#include "syclop/algo/calibration/edge_corner.hpp"
#include "syclop/algo/calibration/radial_lines.hpp"
#include "syclop/algo/core/image.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Which of an arc's two fits is intersected with the lines and gives the curves' bend.
enum class ConicChoice { kBetterFit, kEllipse, kGeneral };

struct PatternDetectorOptions {
  EdgeOptions edges;
  RadialLineOptions lines;  // its radii are set from the nominal sensor
  EdgeCornerOptions corner;
  double innerRadiusPx = 60;  // nothing nearer the centre is used (squares too small)
  double rimMarginPx = 3;     // curve points this close to the mirror's rim are dropped
  ConicChoice conic = ConicChoice::kBetterFit;
  double curveToleranceDeg = 30;  // a curve point's gradient is within this of the radius
  double clusterGapPx = 4;        // radial gap that separates two curve segments
  double minCoverage = 0.4;       // of its interval's width, for a curve segment
  double ringGate = 0.3;          // of the local ring spacing, to label a segment with a row
  double ringContinuityPx = 3;    // radius change of a ring edge from one interval to the next
  double lineGate = 0.3;          // of the local line spacing, to label a line with an edge
  double minMarkContrast = 60;    // grey levels between the mark's disc and its square
  double gatherPx = 2;            // distance to the global line/conic of a corner's edge points
  double cornerMarginPx = 2.5;    // refinement windows stop this short of neighbouring corners
  double minWindowPx = 2.5;       // a corner whose window would be shorter is not used
};

// A calibration point: the refined image of a box corner.
struct CalibrationPoint {
  Vec2<double> pixel;    // refined, pixels, image frame
  Vec2<double> initial;  // the radial line's intersection with the curve's conic
  Vec3<double> box;      // the corner, mm, box frame
  int face = 0;
  int column = 0;
  int row = 0;
};

// A fitted projected horizontal edge: one row of one face.
struct DetectedArc {
  int face = 0;
  int row = 0;
  Conic ellipse, general;  // both fits
  // Sampson distances, pixels, over the arc's points within 1 px of both fits.
  double ellipseRms = 0;
  double generalRms = 0;
  bool generalKept = false;  // the general conic is the one intersected (see ConicChoice)
  int points = 0;
  // The angles about the centre its points span, radians: from angleFrom, growing by `span`;
  // their mean distance from the centre, pixels.
  double angleFrom = 0;
  double span = 0;
  double radius = 0;
  const Conic& kept() const { return generalKept ? general : ellipse; }
};

struct PatternDetection {
  bool found = false;
  std::string failure;                         // why not, when !found
  Vec2<double> centre = Vec2<double>::Zero();  // concurrency point of the radial lines
  Vec2<double> rimCentre = Vec2<double>::Zero();
  double rimRadius = 0;  // the mirror rim's image, fitted to where the radial lines end
  std::vector<EdgePoint> edges;
  std::vector<int> edgeClass;  // per edge: 0 unused, 1 radial line, 2 curve
  std::vector<RadialLine> lines;
  std::vector<int> lineEdge;  // per line: the global vertical-edge index g, or -1
  std::vector<DetectedArc> arcs;
  Vec2<double> markPixel = Vec2<double>::Zero();
  double markContrast = 0;
  // Yaw of the cone frame in the box frame (the rz of the box pose, radians), from the mark.
  double yaw = 0;
  std::vector<CalibrationPoint> points;
  int rejectedCorners = 0;  // intersections found but not refined
};

// Finds the calibration points in images of one pattern taken by sensors near `nominal`.
class PatternDetector {
 public:
  PatternDetector(const CalibrationPattern& pattern, const SensorParams<double>& nominal,
                  const PatternDetectorOptions& options = {});

  PatternDetection detect(const ImageView& image) const;

  const CalibrationPattern& pattern() const { return pattern_; }

 private:
  struct Prediction;
  struct Work;
  Prediction predict(double yaw) const;

  CalibrationPattern pattern_;
  SensorModel<double> nominal_;
  PatternDetectorOptions options_;
  Vec2<double> centreGuess_;
  double angleSign_ = 1;   // +1 when the image angle grows with the box azimuth
  double radiusSign_ = 1;  // +1 when the image radius grows with z
};

}  // namespace syclop
