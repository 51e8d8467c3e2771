// Calibration report pictures, drawn on the hal Canvas.
#include "calibrate_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "syclop/hal/canvas.hpp"

namespace syclop::cli {

namespace {

constexpr Rgb kGreen{40, 220, 60}, kOrange{255, 150, 20}, kBlue{60, 140, 255},
    kMagenta{255, 40, 220}, kCyan{0, 230, 230}, kYellow{255, 230, 0}, kRed{255, 40, 40},
    kGrid{215, 215, 215}, kAxis{60, 60, 60}, kBlack{0, 0, 0};

// Distinct colours for up to eight images, then repeated.
Rgb imageColour(size_t k) {
  static const Rgb c[] = {{230, 25, 75},  {60, 180, 75},  {0, 130, 200},  {245, 130, 48},
                          {145, 30, 180}, {70, 200, 200}, {240, 50, 230}, {128, 128, 0}};
  return c[k % 8];
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// Image pixel coordinates to the overlay's, `s` times larger (pixel centres to pixel centres,
// SPEC §2).
struct Zoom {
  double s;
  double x(double u) const { return (u + 0.5) * s - 0.5; }
  double y(double v) const { return (v + 0.5) * s - 0.5; }
};

// The conic's points along rays from the centre, over the arc's angles, each the root nearest
// the previous one (the first nearest the arc's mean radius, within 10 px). A ring runs within
// 14 degrees of the tangent to the circle about the centre (|dr/dangle| < r / 4): where the
// conic's root moves faster, the conic has left the edge it was fitted to (a fit of a short
// arc can bend away within its points' span) and is not drawn.
void drawArc(Canvas& cv, const Zoom& z, const DetectedArc& arc, const Vec2<double>& centre, Rgb c) {
  const int steps = 160;
  bool have = false, started = false;
  Vec2<double> prev = Vec2<double>::Zero();
  double lastR = arc.radius;
  for (int s = 0; s <= steps; ++s) {
    const double a = arc.angleFrom + arc.span * s / steps;
    const Vec2<double> d(std::cos(a), std::sin(a));
    double t[2];
    const int n = intersectLine(arc.kept(), centre, d, t);
    const double gate = started ? 0.1 + 0.25 * lastR * arc.span / steps : 10;
    double best = -1;
    for (int k = 0; k < n; ++k)
      if (t[k] > 0 && std::abs(t[k] - lastR) < gate &&
          (best < 0 || std::abs(t[k] - lastR) < std::abs(best - lastR)))
        best = t[k];
    if (best < 0) {
      have = false;
      continue;
    }
    const Vec2<double> p = centre + best * d;
    if (have) cv.line(z.x(prev.x()), z.y(prev.y()), z.x(p.x()), z.y(p.y()), c);
    prev = p, have = started = true, lastR = best;
  }
}

// The grey image enlarged `scale` times (nearest pixel), as the overlay's background.
Image enlarge(const Image& img, int scale) {
  Image out(img.width() * scale, img.height() * scale);
  for (int j = 0; j < out.height(); ++j)
    for (int i = 0; i < out.width(); ++i) out.at(i, j) = img.at(i / scale, j / scale);
  return out;
}

// A plot frame: data (x0..x1, y0..y1) mapped into the pixel box (px, py, w, h), y up.
struct Frame {
  int px, py, w, h;
  double x0, x1, y0, y1;
  double u(double x) const { return px + (x - x0) / (x1 - x0) * w; }
  double v(double y) const { return py + h - (y - y0) / (y1 - y0) * h; }
  bool inside(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

void drawFrame(Canvas& cv, const Frame& f, int ticks, const char* xfmt, const char* yfmt,
               const std::string& xlabel, const std::string& ylabel, const std::string& title) {
  for (int k = 0; k <= ticks; ++k) {
    const double x = f.x0 + (f.x1 - f.x0) * k / ticks, y = f.y0 + (f.y1 - f.y0) * k / ticks;
    cv.line(f.u(x), f.py, f.u(x), f.py + f.h, kGrid);
    cv.line(f.px, f.v(y), f.px + f.w, f.v(y), kGrid);
    const std::string xs = fmt(xfmt, x), ys = fmt(yfmt, y);
    cv.text(int(f.u(x)) - Canvas::textWidth(xs, 1) / 2, f.py + f.h + 6, xs, kAxis, 1);
    cv.text(f.px - Canvas::textWidth(ys, 1) - 6, int(f.v(y)) - 3, ys, kAxis, 1);
  }
  cv.line(f.px, f.py, f.px, f.py + f.h, kAxis);
  cv.line(f.px, f.py + f.h, f.px + f.w, f.py + f.h, kAxis);
  cv.line(f.px + f.w, f.py, f.px + f.w, f.py + f.h, kAxis);
  cv.line(f.px, f.py, f.px + f.w, f.py, kAxis);
  cv.text(f.px + f.w / 2 - Canvas::textWidth(xlabel, 1) / 2, f.py + f.h + 22, xlabel, kBlack, 1);
  cv.text(f.px, f.py - 14, ylabel, kBlack, 1);
  cv.text(f.px + f.w / 2 - Canvas::textWidth(title, 2) / 2, f.py - 40, title, kBlack, 2);
}

}  // namespace

Status writeOverlay(const std::string& path, const ReportImage& r, double gain) {
  // Twice the image size, so that the points and the residual vectors are visible.
  const Zoom z{2};
  Canvas cv(enlarge(*r.image, 2));
  const PatternDetection& d = *r.detection;
  for (size_t l = 0; l < d.lines.size(); ++l) {
    const RadialLine& line = d.lines[l];
    const Vec2<double> a = line.point + line.rMin * line.direction;
    const Vec2<double> b = line.point + line.rMax * line.direction;
    cv.line(z.x(a.x()), z.y(a.y()), z.x(b.x()), z.y(b.y()), d.lineEdge[l] >= 0 ? kGreen : kOrange);
  }
  for (const DetectedArc& arc : d.arcs) drawArc(cv, z, arc, d.centre, kBlue);
  cv.circle(z.x(d.markPixel.x()), z.y(d.markPixel.y()), 16, kMagenta);
  cv.circle(z.x(d.markPixel.x()), z.y(d.markPixel.y()), 17, kMagenta);
  cv.cross(z.x(d.centre.x()), z.y(d.centre.y()), 6, kMagenta);
  const ImageCalibration* c = r.calibration;
  for (size_t k = 0; k < d.points.size(); ++k) {
    const Vec2<double>& p = d.points[k].pixel;
    const bool inl = !c || (k < c->inlier.size() && c->inlier[k]);
    cv.circle(z.x(p.x()), z.y(p.y()), 3, inl ? kCyan : kRed);
    if (!c || k >= c->residual.size() || !c->residual[k].allFinite()) continue;
    const Vec2<double> q = p + gain * c->residual[k];
    cv.line(z.x(p.x()), z.y(p.y()), z.x(q.x()), z.y(q.y()), inl ? kYellow : kRed, 2);
  }
  // Legend on the black corners of the frame.
  const Rgb white{255, 255, 255};
  cv.text(16, 16, r.name, white, 3);
  std::string stats = std::to_string(d.points.size()) + " calibration points";
  if (c)
    stats += ", " + std::to_string(c->inliers) + " inliers, RMS " + fmt("%.4f", c->rmsPx) + " px";
  cv.text(16, 48, stats, white, 2);
  const int y = cv.height() - 150;
  cv.text(16, y, "radial lines (identified)", kGreen, 2);
  cv.text(16, y + 20, "radial lines not identified", kOrange, 2);
  cv.text(16, y + 40, "conics of the curves", kBlue, 2);
  cv.text(16, y + 60, "calibration points", kCyan, 2);
  cv.text(16, y + 80, "residual x" + fmt("%.0f", gain) + " (projected - observed)", kYellow, 2);
  cv.text(16, y + 100, "outliers", kRed, 2);
  cv.text(16, y + 120, "reference mark, centre", kMagenta, 2);
  return cv.writePng(path);
}

Status writeResidualPlots(const std::string& path, const std::vector<ReportImage>& images,
                          double rmsPx) {
  const int w = 1200, h = 620;
  Canvas cv(w, h);
  double maxNorm = 0, maxRadius = 0;
  for (const ReportImage& r : images)
    for (size_t k = 0; k < r.detection->points.size(); ++k) {
      if (!r.calibration->inlier[k]) continue;
      maxNorm = std::max(maxNorm, r.calibration->residual[k].norm());
      maxRadius = std::max(maxRadius, (r.detection->points[k].pixel - r.detection->centre).norm());
    }
  // Scatter of (du, dv).
  const double lim = std::max(0.05, std::ceil(maxNorm * 1.1 / 0.05) * 0.05);
  const Frame sc{90, 90, 440, 440, -lim, lim, -lim, lim};
  drawFrame(cv, sc, 4, "%.2f", "%.2f", "du (px)", "dv (px)", "Residuals (projected - observed)");
  const double rr = rmsPx / (2 * lim) * sc.w;
  cv.circle(sc.u(0), sc.v(0), rr, kAxis);
  cv.text(int(sc.u(0) + rr * 0.72) + 4, int(sc.v(0) - rr * 0.72) - 10, "RMS " + fmt("%.4f", rmsPx),
          kAxis, 1);
  // Norm against radius.
  const double rmax = std::ceil(std::max(1.0, maxRadius) / 50) * 50;
  const Frame nr{680, 90, 480, 440, 0, rmax, 0, lim};
  drawFrame(cv, nr, 5, "%.0f", "%.3f", "distance from the image centre (px)", "|residual| (px)",
            "Residual norm vs radius");
  for (size_t i = 0; i < images.size(); ++i) {
    const ReportImage& r = images[i];
    const Rgb col = imageColour(i);
    for (size_t k = 0; k < r.detection->points.size(); ++k) {
      if (!r.calibration->inlier[k]) continue;
      const Vec2<double> e = r.calibration->residual[k];
      if (sc.inside(e.x(), -e.y())) cv.disc(sc.u(e.x()), sc.v(-e.y()), 1.5, col);
      const double rad = (r.detection->points[k].pixel - r.detection->centre).norm();
      if (nr.inside(rad, e.norm())) cv.disc(nr.u(rad), nr.v(e.norm()), 1.5, col);
    }
    cv.text(90 + int(i % 4) * 270, h - 40 + int(i / 4) * 14, r.name, col, 1);
  }
  cv.text(90, sc.py + sc.h + 40, "dv grows downwards, as in the image", kAxis, 1);
  return cv.writePng(path);
}

}  // namespace syclop::cli
