// Calibration points of a calibration-box image. The stages, each on the previous one's output:
//   1. Canny-Deriche edge points;
//   2. radial lines (simplified Hough over the angle about the centre), their points set aside;
//   3. the remaining points with a near-radial gradient, cut by the radial lines into segments
//      (one per square edge), grouped by radius;
//   4. the reference mark: the cell between two lines and two segments whose middle is bright
//      and whose corners are dark; it names its two lines (columns) and segments (rows);
//   5. lines named by walking around from the mark, matching the angular steps between
//      consecutive lines with those the nominal sensor predicts between the box's vertical
//      edges (a missing line shows as a double step); segments named row by row in each interval
//      by an affine map of the nominal ring radii, carried from interval to interval;
//   6. one conic per (face, row), intersections with the lines, local sub-pixel refinement.
// The nominal sensor serves only for these topological predictions (directions, orders, ratios
// of spacings), which stay right for sensors within ordinary tolerances of it.
#include "syclop/algo/calibration/pattern_detector.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int mod(int a, int n) {
  return ((a % n) + n) % n;
}

double cross(const Vec2<double>& a, const Vec2<double>& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Bilinear grey level, 0 outside the image.
double sample(const ImageView& img, const Vec2<double>& p) {
  const int i = int(std::floor(p.x()));
  const int j = int(std::floor(p.y()));
  if (i < 0 || j < 0 || i + 1 >= img.width || j + 1 >= img.height) return 0;
  const double fx = p.x() - i;
  const double fy = p.y() - j;
  return (1 - fy) * ((1 - fx) * img.at(i, j) + fx * img.at(i + 1, j)) +
         fy * ((1 - fx) * img.at(i, j + 1) + fx * img.at(i + 1, j + 1));
}

// A run of curve points in one interval between two lines: one square's horizontal edge.
struct Segment {
  std::vector<int> members;  // edge indices
  double radius = 0;         // mean distance from the centre, pixels
  int row = -1;              // pattern row once labelled
};

// Algebraic (Kasa) circle fit with two rounds of outlier rejection: centre and radius.
bool fitCircle(const std::vector<Vec2<double>>& pts, Vec2<double>* centre, double* radius) {
  std::vector<bool> use(pts.size(), true);
  for (int pass = 0; pass < 3; ++pass) {
    Mat<double, 3, 3> a = Mat<double, 3, 3>::Zero();
    Mat<double, 3, 1> b = Mat<double, 3, 1>::Zero();
    int n = 0;
    for (size_t k = 0; k < pts.size(); ++k) {
      if (!use[k]) continue;
      const Mat<double, 3, 1> row(pts[k].x(), pts[k].y(), 1);
      a += row * row.transpose();
      b += row * pts[k].squaredNorm();
      ++n;
    }
    if (n < 5) return false;
    const Mat<double, 3, 1> x = a.ldlt().solve(b);
    *centre = Vec2<double>(x[0] / 2, x[1] / 2);
    const double r2 = x[2] + centre->squaredNorm();
    if (!(r2 > 0)) return false;
    *radius = std::sqrt(r2);
    for (size_t k = 0; k < pts.size(); ++k)
      use[k] = std::abs((pts[k] - *centre).norm() - *radius) < (pass == 0 ? 8.0 : 3.0);
  }
  return true;
}

// The points within 1 px of a fitted curve: the ones a fit keeps.
std::vector<Vec2<double>> nearConic(const Conic& c, const std::vector<Vec2<double>>& pts) {
  std::vector<Vec2<double>> near;
  for (const Vec2<double>& p : pts)
    if (c.distance(p) < 1.0) near.push_back(p);
  return near;
}

}  // namespace

// What the nominal sensor predicts for a box yaw: per vertical edge g its image direction (the
// angle of the outward direction of its projection, radians), per interval g (between edges g
// and g + 1 of one face) and row the image radius of the middle of that square edge about the
// nominal centre, and the image angle of the mark.
struct PatternDetector::Prediction {
  std::vector<double> edgeDirection;
  std::vector<std::vector<double>> ringRadius;  // [g][row]
  double markAngle = kNaN;
};

PatternDetector::PatternDetector(const CalibrationPattern& pattern,
                                 const SensorParams<double>& nominal,
                                 const PatternDetectorOptions& options)
    : pattern_(pattern), nominal_(nominal), options_(options) {
  Vec2<double> apex;
  if (!projectPinhole(nominal, nominal.ct, &apex))
    apex = Vec2<double>(nominal.width / 2.0, nominal.height / 2.0);
  centreGuess_ = apex;
  // Orientation of the image relative to the box, from two corners of the reference face.
  const int f = pattern.referenceFace;
  const int c = pattern.referenceColumn;
  const int r = pattern.referenceRow;
  Vec2<double> p0, p1, p2;
  if (projectExactCone(nominal_, pattern.corner(f, c, r + 0.5), &p0) == Visibility::kSeen &&
      projectExactCone(nominal_, pattern.corner(f, c + 1, r + 0.5), &p1) == Visibility::kSeen &&
      projectExactCone(nominal_, pattern.corner(f, c + 0.5, r + 1), &p2) == Visibility::kSeen) {
    angleSign_ = cross(p0 - apex, p1 - apex) > 0 ? 1 : -1;
    const Vec2<double> m = 0.5 * (p0 + p1);
    radiusSign_ = (p2 - apex).norm() > (m - apex).norm() ? 1 : -1;
  }
  // The annulus for line finding: from the inner radius to beyond the rim's nominal image.
  double rim = 0;
  for (int k = 0; k < 36; ++k) {
    const double a = 2 * kPi<double> * k / 36;
    const Vec3<double> pc(nominal.mirrorRadius * std::cos(a), nominal.mirrorRadius * std::sin(a),
                          nominal.mirrorHeight);
    Vec2<double> px;
    if (projectPinhole(nominal, nominal_.coneToCamera(pc), &px))
      rim = std::max(rim, (px - apex).norm());
  }
  options_.lines.minRadius = options.innerRadiusPx;
  options_.lines.maxRadius = rim > 0 ? rim + 20 : 1e9;
}

PatternDetector::Prediction PatternDetector::predict(double yaw) const {
  Prediction prediction;
  const int edgeCount = pattern_.verticalEdges();
  const int per = pattern_.edgesPerFace();
  prediction.edgeDirection.assign(size_t(edgeCount), kNaN);
  prediction.ringRadius.assign(size_t(edgeCount),
                               std::vector<double>(size_t(pattern_.rows + 1), kNaN));
  Pose<double> pose;
  pose.r.z() = yaw;
  const PoseTransform<double> tf(pose);
  auto project = [&](const Vec3<double>& box, Vec2<double>* px) {
    return projectExactCone(nominal_, tf.toCone(box), px) == Visibility::kSeen;
  };
  for (int g = 0; g < edgeCount; ++g) {
    const int f = g / per;
    const int c = g % per;
    Vec2<double> inner = Vec2<double>::Zero();
    Vec2<double> outer = Vec2<double>::Zero();
    double rin = 1e300;
    double rout = -1;
    for (int r = 0; r <= pattern_.rows; ++r) {
      Vec2<double> px;
      if (!project(pattern_.corner(f, c, r), &px)) continue;
      const double rad = (px - centreGuess_).norm();
      if (rad < options_.innerRadiusPx) continue;
      if (rad < rin) rin = rad, inner = px;
      if (rad > rout) rout = rad, outer = px;
    }
    if (rout > rin + 10) {
      const Vec2<double> d = outer - inner;
      prediction.edgeDirection[size_t(g)] = std::atan2(d.y(), d.x());
    }
    if (c + 1 >= per) continue;
    for (int r = 0; r <= pattern_.rows; ++r) {
      Vec2<double> px;
      if (project(pattern_.corner(f, c + 0.5, r), &px))
        prediction.ringRadius[size_t(g)][size_t(r)] = (px - centreGuess_).norm();
    }
  }
  Vec2<double> px;
  const int f = pattern_.referenceFace;
  if (project(pattern_.corner(f, pattern_.referenceColumn + 0.5, pattern_.referenceRow + 0.5),
              &px)) {
    const Vec2<double> d = px - centreGuess_;
    prediction.markAngle = std::atan2(d.y(), d.x());
  }
  return prediction;
}

// One detection's state, handed from stage to stage (a nested type: it reads the detector's
// configuration). Each stage returns false, with out.failure set, when the image cannot go on.
struct PatternDetector::Work {
  const PatternDetector& det;
  const ImageView& image;
  PatternDetection& out;
  // vertical edges, edges per face, the mark's first edge
  int edgeCount = 0;
  int per = 0;
  int gMark = 0;
  std::vector<int> lineOfPoint;  // per edge point: its radial line, or -1
  std::vector<int> curvePoints;  // edge points with a near-radial gradient
  int markLine = -1;             // the mark's interval [markLine, markLine + 1]
  double markInner = 0;
  double markOuter = 0;
  Prediction prediction;                           // at the yaw the mark gives
  std::vector<int> lineOfEdge;                     // per vertical edge g: its line, or -1
  std::vector<std::vector<Segment>> segmentsOf;    // per interval g: labelled segments
  std::vector<std::pair<double, double>> ringMap;  // per interval g: r = a + b r_nominal
  std::vector<std::vector<int>> arcOf;             // [face][row]: index in out.arcs, -1
  std::vector<int> atPixel;                        // edge point per pixel, -1

  Work(const PatternDetector& d, const ImageView& img, PatternDetection& o)
      : det(d), image(img), out(o) {
    edgeCount = d.pattern_.verticalEdges();
    per = d.pattern_.edgesPerFace();
    gMark = d.pattern_.referenceFace * per + d.pattern_.referenceColumn;
  }

  bool fail(const std::string& why) {
    out.found = false;
    out.failure = why;
    return false;
  }

  bool run() {
    if (image.width != det.nominal_.params().width || image.height != det.nominal_.params().height)
      return fail("image size differs from the sensor's");
    if (!findLines() || !findMark()) return false;
    nameLines();
    if (!labelRows()) return false;
    fitArcs();
    refineCorners();
    if (out.points.empty()) return fail("no calibration point could be identified");
    out.found = true;
    return true;
  }

  // 1-3. Edges, radial lines, the rim, and the points left for the curves.
  bool findLines() {
    const PatternDetectorOptions& o = det.options_;
    out.edges = detectEdges(image, o.edges);
    out.edgeClass.assign(out.edges.size(), 0);
    RadialLines radial = findRadialLines(out.edges, det.centreGuess_, o.lines);
    out.centre = radial.centre;
    out.lines = std::move(radial.lines);
    lineOfPoint = std::move(radial.lineOf);
    out.lineEdge.assign(out.lines.size(), -1);
    if (out.lines.size() < 8)
      return fail("only " + std::to_string(out.lines.size()) + " radial lines found");
    // The rim: the radial lines end where the mirror does.
    std::vector<Vec2<double>> ends;
    for (const RadialLine& l : out.lines) ends.push_back(l.point + l.rMax * l.direction);
    if (!fitCircle(ends, &out.rimCentre, &out.rimRadius))
      return fail("the mirror rim could not be located");
    const double curveCos = std::cos(degToRad(o.curveToleranceDeg));
    for (size_t k = 0; k < out.edges.size(); ++k) {
      if (lineOfPoint[k] >= 0) continue;
      const Vec2<double> d = out.edges[k].position - out.centre;
      const double r = d.norm();
      if (r < o.innerRadiusPx || !insideRim(out.edges[k].position)) continue;
      if (std::abs(out.edges[k].normal.dot(d)) < curveCos * r) continue;
      curvePoints.push_back(int(k));
    }
    atPixel.assign(size_t(image.width) * image.height, -1);
    for (size_t k = 0; k < out.edges.size(); ++k)
      atPixel[size_t(out.edges[k].j) * image.width + out.edges[k].i] = int(k);
    return true;
  }

  bool insideRim(const Vec2<double>& p) const {
    return (p - out.rimCentre).norm() < out.rimRadius - det.options_.rimMarginPx;
  }
  double angleOf(const Vec2<double>& p) const {
    return std::atan2(p.y() - out.centre.y(), p.x() - out.centre.x());
  }

  // The curve points between two lines, la at the smaller angle (strictly, 1.5 px clear of
  // both), cut into segments where the radius jumps.
  std::vector<Segment> segmentsBetween(const RadialLine& la, const RadialLine& lb) const {
    const PatternDetectorOptions& o = det.options_;
    std::vector<std::pair<double, int>> byRadius;
    const double width = wrapAngle(lb.angle - la.angle);
    for (int k : curvePoints) {
      const Vec2<double>& p = out.edges[size_t(k)].position;
      if (cross(la.direction, p - la.point) < 1.5 || cross(lb.direction, p - lb.point) > -1.5)
        continue;
      // Both tests hold on the far side of the centre too; keep the sector itself.
      const double a = wrapAngle(angleOf(p) - la.angle);
      if (a < -0.1 || a > width + 0.1) continue;
      byRadius.push_back({(p - out.centre).norm(), k});
    }
    std::sort(byRadius.begin(), byRadius.end());
    std::vector<Segment> segs;
    size_t start = 0;
    for (size_t k = 1; k <= byRadius.size(); ++k) {
      if (k < byRadius.size() && byRadius[k].first - byRadius[k - 1].first <= o.clusterGapPx)
        continue;
      Segment s;
      double amin = 1e9;
      double amax = -1e9;
      double rs = 0;
      for (size_t m = start; m < k; ++m) {
        const double a =
            wrapAngle(angleOf(out.edges[size_t(byRadius[m].second)].position) - la.angle);
        amin = std::min(amin, a);
        amax = std::max(amax, a);
        rs += byRadius[m].first;
        s.members.push_back(byRadius[m].second);
      }
      s.radius = rs / double(k - start);
      // Coverage of the part of the interval clear of the two lines (1.5 px each side).
      const double usable = std::max(1.0, width * s.radius - 3.0);
      if (s.members.size() >= 3 && (amax - amin) * s.radius >= o.minCoverage * usable)
        segs.push_back(std::move(s));
      start = k;
    }
    return segs;
  }

  // 4. The mark: over the intervals between consecutive lines, the cell with the brightest
  // middle relative to its corners. A cell is bounded by segments that continue into a
  // neighbouring interval (a ring edge does, within a few pixels; the edges of the mark's own
  // disc do not, and must not be taken for the cell's bounds). Then the box yaw it gives, and
  // the nominal predictions at that yaw.
  bool findMark() {
    const PatternDetectorOptions& o = det.options_;
    const int nl = int(out.lines.size());
    std::vector<std::vector<Segment>> segs(static_cast<size_t>(nl));
    std::vector<double> widths(static_cast<size_t>(nl), 0);
    for (int j = 0; j < nl; ++j) {
      const RadialLine& la = out.lines[size_t(j)];
      const RadialLine& lb = out.lines[size_t((j + 1) % nl)];
      widths[size_t(j)] = wrapAngle(lb.angle - la.angle);
      if (widths[size_t(j)] >= degToRad(1.0) && widths[size_t(j)] <= degToRad(8.0))
        segs[size_t(j)] = segmentsBetween(la, lb);
    }
    auto continues = [&](int j, double r) {
      for (int n : {j - 1, j + 1})
        for (const Segment& s : segs[size_t(mod(n, nl))])
          if (std::abs(s.radius - r) < o.ringContinuityPx) return true;
      return false;
    };
    double best = -1e9;
    double second = -1e9;
    for (int j = 0; j < nl; ++j) {
      std::vector<double> bounds;
      for (const Segment& s : segs[size_t(j)])
        if (continues(j, s.radius)) bounds.push_back(s.radius);
      const double width = widths[size_t(j)];
      const double am = out.lines[size_t(j)].angle + 0.5 * width;
      for (size_t s = 0; s + 1 < bounds.size(); ++s) {
        const double r0 = bounds[s];
        const double r1 = bounds[s + 1];
        const double rm = 0.5 * (r0 + r1);
        auto at = [&](double da, double dr) {
          const double a = am + da * width;
          const double r = rm + dr * (r1 - r0);
          return sample(image, out.centre + r * Vec2<double>(std::cos(a), std::sin(a)));
        };
        const double corners =
            0.25 * (at(-0.32, -0.32) + at(0.32, -0.32) + at(-0.32, 0.32) + at(0.32, 0.32));
        const double score = at(0, 0) - corners;
        if (score > best) {
          second = best;
          best = score;
          markLine = j;
          markInner = r0;
          markOuter = r1;
          out.markPixel = out.centre + rm * Vec2<double>(std::cos(am), std::sin(am));
        } else if (score > second) {
          second = score;
        }
      }
    }
    out.markContrast = best;
    if (markLine < 0 || best < o.minMarkContrast)
      return fail("reference mark not found (best contrast " + std::to_string(int(best)) +
                  " grey levels)");
    if (second > 0.6 * best) return fail("reference mark ambiguous: two candidates");
    out.yaw = -wrapAngle(angleOf(out.markPixel) - det.predict(0).markAngle) / det.angleSign_;
    prediction = det.predict(out.yaw);
    return true;
  }

  // 5a. Lines: the mark's two, then around in the direction of growing g, each next line
  // matched to the edge whose predicted angular step from the last named one fits its own.
  void nameLines() {
    const int nl = int(out.lines.size());
    const double gate = det.options_.lineGate;
    const bool up = det.angleSign_ > 0;
    const int jLo = up ? markLine : (markLine + 1) % nl;
    const int jHi = up ? (markLine + 1) % nl : markLine;
    out.lineEdge[size_t(jLo)] = gMark;
    out.lineEdge[size_t(jHi)] = gMark + 1;
    // g unwrapped: gMark .. gMark + edgeCount - 1
    int cur = jHi;
    int gCur = gMark + 1;
    for (int t = 1; t < nl - 1; ++t) {
      const int j = mod(jHi + (up ? t : -t), nl);
      const double obs = wrapAngle(out.lines[size_t(j)].angle - out.lines[size_t(cur)].angle);
      int bestM = 0;
      double bestErr = 1e9;
      double bestTol = 0;
      for (int m = 1; m <= 3 && gCur + m < gMark + edgeCount; ++m) {
        const double e0 = prediction.edgeDirection[size_t(mod(gCur, edgeCount))];
        const double e1 = prediction.edgeDirection[size_t(mod(gCur + m, edgeCount))];
        const double eb = prediction.edgeDirection[size_t(mod(gCur + m - 1, edgeCount))];
        if (!std::isfinite(e0 + e1 + eb)) continue;
        const double err = std::abs(obs - wrapAngle(e1 - e0));
        if (err < bestErr) bestErr = err, bestM = m, bestTol = gate * std::abs(wrapAngle(e1 - eb));
      }
      if (bestM == 0 || bestErr > bestTol) continue;  // a line that is no vertical edge
      cur = j;
      gCur += bestM;
      out.lineEdge[size_t(j)] = mod(gCur, edgeCount);
    }
    lineOfEdge.assign(size_t(edgeCount), -1);
    for (int j = 0; j < nl; ++j)
      if (out.lineEdge[size_t(j)] >= 0) lineOfEdge[size_t(out.lineEdge[size_t(j)])] = j;
    for (size_t k = 0; k < out.edges.size(); ++k)
      if (lineOfPoint[k] >= 0 && out.lineEdge[size_t(lineOfPoint[k])] >= 0) out.edgeClass[k] = 1;
  }

  // 5b. Rows: per interval g (both lines named, inside one face), segments labelled through the
  // affine map r = a + b r_nominal, carried from the mark's interval outwards both ways.
  bool labelRows() {
    const CalibrationPattern& pat = det.pattern_;
    segmentsOf.assign(size_t(edgeCount), {});
    ringMap.assign(size_t(edgeCount), {kNaN, kNaN});
    const std::vector<double>& nom = prediction.ringRadius[size_t(gMark)];
    const int r0 = pat.referenceRow;
    const int r1 = r0 + 1;
    const double in = det.radiusSign_ > 0 ? markInner : markOuter;
    const double outR = det.radiusSign_ > 0 ? markOuter : markInner;
    if (!std::isfinite(nom[size_t(r0)] + nom[size_t(r1)]))
      return fail("the nominal sensor does not see the reference mark's rows");
    const double b0 = (outR - in) / (nom[size_t(r1)] - nom[size_t(r0)]);
    const double a0 = in - b0 * nom[size_t(r0)];
    // A sensor within ordinary tolerances of the nominal one scales ring spacings by a few %.
    if (!(b0 > 0.8 && b0 < 1.25))
      return fail("the reference mark's square has an unexpected size (" +
                  std::to_string(int(std::lround(100 * b0))) + " % of the nominal)");
    double a = a0;
    double b = b0;
    for (int t = 0; t < edgeCount / 2; ++t) labelInterval(mod(gMark + t, edgeCount), &a, &b);
    a = a0;
    b = b0;
    for (int t = 1; t <= edgeCount - edgeCount / 2; ++t)
      labelInterval(mod(gMark - t, edgeCount), &a, &b);
    return true;
  }

  void labelInterval(int g, double* a, double* b) {
    const int ja = lineOfEdge[size_t(g)];
    const int jb = lineOfEdge[size_t(mod(g + 1, edgeCount))];
    if (g % per == per - 1 || ja < 0 || jb < 0) return;
    const RadialLine& la = out.lines[size_t(ja)];
    const RadialLine& lb = out.lines[size_t(jb)];
    std::vector<Segment> segs =
        det.angleSign_ > 0 ? segmentsBetween(la, lb) : segmentsBetween(lb, la);
    const std::vector<double>& nom = prediction.ringRadius[size_t(g)];
    std::vector<int> best(nom.size(), -1);
    std::vector<double> bestErr(nom.size(), 1e9);
    for (size_t s = 0; s < segs.size(); ++s) {
      int row = -1;
      double err = 1e9;
      double gate = 0;
      for (size_t r = 0; r < nom.size(); ++r) {
        if (!std::isfinite(nom[r])) continue;
        const double e = std::abs(segs[s].radius - (*a + *b * nom[r]));
        if (e >= err) continue;
        double spacing = 1e9;
        if (r > 0 && std::isfinite(nom[r - 1])) spacing = std::abs(nom[r] - nom[r - 1]);
        if (r + 1 < nom.size() && std::isfinite(nom[r + 1]))
          spacing = std::min(spacing, std::abs(nom[r + 1] - nom[r]));
        err = e;
        row = int(r);
        gate = det.options_.ringGate * *b * spacing;
      }
      if (row >= 0 && err < gate && err < bestErr[size_t(row)])
        best[size_t(row)] = int(s), bestErr[size_t(row)] = err;
    }
    // Refit the map on this interval's labels (least squares of the radii on the nominal ones).
    double sw = 0;
    double sx = 0;
    double sy = 0;
    double sxx = 0;
    double sxy = 0;
    for (size_t r = 0; r < nom.size(); ++r) {
      if (best[r] < 0) continue;
      segs[size_t(best[r])].row = int(r);
      const double x = nom[r];
      const double y = segs[size_t(best[r])].radius;
      sw += 1;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
    }
    if (sw >= 2) {
      const double d = sw * sxx - sx * sx;
      const double nb = std::abs(d) > 1e-9 ? (sw * sxy - sx * sy) / d : kNaN;
      if (nb > 0.8 && nb < 1.25) *b = nb, *a = (sy - nb * sx) / sw;
    } else if (sw == 1) {
      *a = sy - *b * sx;
    }
    for (Segment& s : segs)
      if (s.row >= 0) segmentsOf[size_t(g)].push_back(std::move(s));
    ringMap[size_t(g)] = {*a, *b};
  }

  // 6a. One arc per (face, row): the paper's ellipse and the general conic, each fitted once on
  // all its points and again without those more than 1 px from it (points at the X-junctions,
  // where the non-maximum suppression strays), compared on the points both keep.
  void fitArcs() {
    const CalibrationPattern& pat = det.pattern_;
    const int nf = int(pat.faces.size());
    arcOf.assign(size_t(nf), std::vector<int>(size_t(pat.rows + 1), -1));
    for (int f = 0; f < nf; ++f)
      for (int r = 0; r <= pat.rows; ++r) {
        std::vector<Vec2<double>> pts;
        std::vector<int> idx;
        for (int c = 0; c + 1 < per; ++c)
          for (const Segment& s : segmentsOf[size_t(f * per + c)])
            if (s.row == r)
              for (int k : s.members)
                pts.push_back(out.edges[size_t(k)].position), idx.push_back(k);
        if (pts.size() < 12) continue;
        auto robustFit = [&](ConicKind kind) -> std::optional<Conic> {
          auto c = fitConic(pts, kind, out.centre);
          if (!c) return c;
          return fitConic(nearConic(*c, pts), kind, out.centre);
        };
        const auto el = robustFit(ConicKind::kAxisAlignedEllipse);
        const auto ge = robustFit(ConicKind::kGeneral);
        if (!el || !ge) continue;
        DetectedArc arc;
        arc.face = f;
        arc.row = r;
        arc.ellipse = *el;
        arc.general = *ge;
        std::vector<Vec2<double>> common;
        for (const Vec2<double>& p : pts)
          if (el->distance(p) < 1.0 && ge->distance(p) < 1.0) common.push_back(p);
        arc.ellipseRms = conicRms(*el, common);
        arc.generalRms = conicRms(*ge, common);
        const ConicChoice choice = det.options_.conic;
        arc.generalKept = choice == ConicChoice::kGeneral ||
                          (choice == ConicChoice::kBetterFit && arc.generalRms < arc.ellipseRms);
        arc.points = int(pts.size());
        // Extent and mean radius of the points the kept fit keeps.
        const std::vector<Vec2<double>> kept = nearConic(arc.kept(), pts);
        if (kept.empty()) continue;
        const double ref = angleOf(kept[0]);
        double lo = 0;
        double hi = 0;
        for (const Vec2<double>& p : kept) {
          const double a = wrapAngle(angleOf(p) - ref);
          lo = std::min(lo, a);
          hi = std::max(hi, a);
          arc.radius += (p - out.centre).norm() / double(kept.size());
        }
        arc.angleFrom = ref + lo;
        arc.span = hi - lo;
        arcOf[size_t(f)][size_t(r)] = int(out.arcs.size());
        out.arcs.push_back(arc);
        for (int k : idx) out.edgeClass[size_t(k)] = 2;
      }
  }

  // Radius of row r in interval g: its segment's if found, else the interval's map.
  double rowRadius(int g, int r) const {
    if (g < 0 || g >= edgeCount || g % per == per - 1) return kNaN;
    for (const Segment& s : segmentsOf[size_t(g)])
      if (s.row == r) return s.radius;
    const auto [a, b] = ringMap[size_t(g)];
    const double n =
        r >= 0 && r <= det.pattern_.rows ? prediction.ringRadius[size_t(g)][size_t(r)] : kNaN;
    return std::isfinite(a) ? a + b * n : kNaN;
  }
  bool hasSegment(int g, int r) const {
    for (const Segment& s : segmentsOf[size_t(g)])
      if (s.row == r) return true;
    return false;
  }
  // Where line j meets the conic of (f, r), the root nearest the radius `near` (within 3 px).
  bool meet(int j, int f, int r, double near, Vec2<double>* p) const {
    if (j < 0 || r < 0 || r > det.pattern_.rows || arcOf[size_t(f)][size_t(r)] < 0) return false;
    const RadialLine& l = out.lines[size_t(j)];
    double t[2];
    const int n = intersectLine(out.arcs[size_t(arcOf[size_t(f)][size_t(r)])].kept(), l.point,
                                l.direction, t);
    double bestErr = 1e9;
    for (int k = 0; k < n; ++k) {
      const Vec2<double> q = l.point + t[k] * l.direction;
      const double e = std::abs((q - out.centre).norm() - near);
      if (e < bestErr) bestErr = e, *p = q;
    }
    return bestErr < 3;
  }

  // 6b. The X-corners: each named interior line with each row whose curve it crosses, the
  // intersection refined on the edge points of both around it.
  void refineCorners() {
    const CalibrationPattern& pat = det.pattern_;
    for (int f = 0; f < int(pat.faces.size()); ++f)
      for (int c = 1; c + 1 < per; ++c)
        for (int r = 1; r < pat.rows; ++r) {
          const int g = f * per + c;
          if (lineOfEdge[size_t(g)] < 0 || !hasSegment(g - 1, r) || !hasSegment(g, r)) continue;
          // The mark's disc bends the edge responses near its square's corners (0.1 px).
          if (f == pat.referenceFace &&
              (c == pat.referenceColumn || c == pat.referenceColumn + 1) &&
              (r == pat.referenceRow || r == pat.referenceRow + 1))
            continue;
          CalibrationPoint cp;
          if (!refineCorner(f, c, r, &cp)) {
            ++out.rejectedCorners;
            continue;
          }
          out.points.push_back(cp);
        }
  }

  bool refineCorner(int f, int c, int r, CalibrationPoint* cp) const {
    const PatternDetectorOptions& o = det.options_;
    const int g = f * per + c;
    const int j = lineOfEdge[size_t(g)];
    const RadialLine& line = out.lines[size_t(j)];
    const double near = 0.5 * (rowRadius(g - 1, r) + rowRadius(g, r));
    Vec2<double> q;
    if (!meet(j, f, r, near, &q)) return false;
    // Windows: short of the neighbouring corners (along the line rows r +- 1, along the curve
    // columns c +- 1) and of the rim, the same length on both sides of the corner.
    double wLine = 1e9;
    double wCurve = 1e9;
    for (int dr : {-1, 1}) {
      const double rr = 0.5 * (rowRadius(g - 1, r + dr) + rowRadius(g, r + dr));
      Vec2<double> qn;
      double dist = std::isfinite(rr) ? std::abs(rr - (q - out.centre).norm()) : 1e9;
      if (meet(j, f, r + dr, rr, &qn)) dist = (qn - q).norm();
      wLine = std::min(wLine, dist);
    }
    for (int dc : {-1, 1}) {
      Vec2<double> qn;
      if (meet(lineOfEdge[size_t(g + dc)], f, r, near, &qn))
        wCurve = std::min(wCurve, (qn - q).norm());
    }
    const double toRim = out.rimRadius - (q - out.rimCentre).norm() - o.rimMarginPx;
    wLine = std::min(wLine - o.cornerMarginPx, toRim);
    wCurve -= o.cornerMarginPx;
    if (wLine < o.minWindowPx || wCurve < o.minWindowPx || wCurve > 1e8) return false;

    const Conic& conic = out.arcs[size_t(arcOf[size_t(f)][size_t(r)])].kept();
    const Vec2<double> gq = conic.gradient(q).normalized();
    EdgeNearCorner ea, eb;
    ea.tangent = line.direction;
    ea.halfWindow = wLine;
    eb.tangent = Vec2<double>(-gq.y(), gq.x());
    eb.halfWindow = wCurve;
    // The curve's window is short (a square's width, 4..20 px), too short to fit its bend
    // without much noise, and a straight fit of a bent edge is off by kappa <s^2> / 2 (0.15 px
    // at the rim). The arc's conic gives the bend: Q(q + s t + h n) = 0 to second order is
    // grad.n h + s^2 t'Ht / 2 = 0 (grad Q is normal to t).
    const Vec2<double> nb(-eb.tangent.y(), eb.tangent.x());
    eb.curvature = -eb.tangent.dot(conic.hessian() * eb.tangent) / conic.gradient(q).dot(nb);

    // The edge points near each edge's global fit, with the gradient across it.
    const double tangentSin = std::sin(degToRad(25.0));
    std::vector<EdgePoint> sideA, sideB;
    const int rad = int(std::ceil(std::max(wLine, wCurve))) + 2;
    const int ci = int(std::lround(q.x()));
    const int cj = int(std::lround(q.y()));
    for (int y = std::max(0, cj - rad); y <= std::min(image.height - 1, cj + rad); ++y)
      for (int x = std::max(0, ci - rad); x <= std::min(image.width - 1, ci + rad); ++x) {
        const int k = atPixel[size_t(y) * image.width + x];
        if (k < 0) continue;
        const EdgePoint& e = out.edges[size_t(k)];
        if (std::abs(e.normal.dot(ea.tangent)) < tangentSin &&
            line.distance(e.position) < o.gatherPx)
          sideA.push_back(e);
        else if (std::abs(e.normal.dot(eb.tangent)) < tangentSin &&
                 conic.distance(e.position) < o.gatherPx)
          sideB.push_back(e);
      }
    ea.points = sideA;
    eb.points = sideB;
    const auto corner = intersectEdges(ea, eb, q, o.corner);
    if (!corner) return false;
    cp->pixel = corner->position;
    cp->initial = q;
    cp->face = f;
    cp->column = c;
    cp->row = r;
    cp->box = det.pattern_.corner(f, c, r);
    return true;
  }
};

PatternDetection PatternDetector::detect(const ImageView& image) const {
  PatternDetection out;
  Work(*this, image, out).run();
  return out;
}

}  // namespace syclop
