// Calibration report pictures, drawn with cairo (plot.hpp) and written as PNG and SVG.
#include "calibrate_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "plot.hpp"

namespace syclop::cli {

namespace {

constexpr Colour kGreen{0.16, 0.86, 0.24};
constexpr Colour kOrange{1.0, 0.59, 0.08};
constexpr Colour kBlue{0.24, 0.55, 1.0};
constexpr Colour kMagenta{1.0, 0.16, 0.86};
constexpr Colour kCyan{0.0, 0.9, 0.9};
constexpr Colour kYellow{1.0, 0.9, 0.0};
constexpr Colour kRed{1.0, 0.16, 0.16};
constexpr Colour kWhite{1, 1, 1};

// Distinct colours for up to eight images, then repeated.
Colour imageColour(size_t k) {
  static const Colour c[] = {{0.90, 0.10, 0.29}, {0.24, 0.71, 0.29}, {0.0, 0.51, 0.78},
                             {0.96, 0.51, 0.19}, {0.57, 0.12, 0.71}, {0.27, 0.78, 0.78},
                             {0.94, 0.20, 0.90}, {0.50, 0.50, 0.0}};
  return c[k % 8];
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// Image coordinates (pixel centres at integers, SPEC §2) to the overlay's, `s` times larger.
struct Zoom {
  double s;
  double x(double u) const { return (u + 0.5) * s; }
  double y(double v) const { return (v + 0.5) * s; }
};

// The conic's points along rays from the centre, over the arc's angles, each the root nearest
// the previous one (the first nearest the arc's mean radius, within 10 px). A ring runs within
// 14 degrees of the tangent to the circle about the centre (|dr/dangle| < r / 4): where the
// conic's root moves faster, the conic has left the edge it was fitted to (a fit of a short
// arc can bend away within its points' span) and is not drawn.
void drawArc(cairo_t* cr, const Zoom& z, const DetectedArc& arc, const Vec2<double>& centre) {
  const int steps = 160;
  bool have = false;
  bool started = false;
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
      have = false;  // the next point starts a new piece
      continue;
    }
    const Vec2<double> p = centre + best * d;
    if (have)
      cairo_line_to(cr, z.x(p.x()), z.y(p.y()));
    else
      cairo_move_to(cr, z.x(p.x()), z.y(p.y()));
    have = true;
    started = true;
    lastR = best;
  }
}

// The grey image as a cairo surface (its own pixels; the overlay scales it).
cairo_surface_t* greySurface(const Image& img) {
  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, img.width(), img.height());
  cairo_surface_flush(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  if (data) {
    for (int j = 0; j < img.height(); ++j) {
      auto* row = reinterpret_cast<std::uint32_t*>(data + std::ptrdiff_t(j) * stride);
      for (int i = 0; i < img.width(); ++i) {
        const std::uint32_t g = img.at(i, j);
        row[i] = (g << 16) | (g << 8) | g;
      }
    }
  }
  cairo_surface_mark_dirty(surface);
  return surface;
}

void circle(cairo_t* cr, double x, double y, double r, Colour c, double width) {
  cairo_new_path(cr);
  cairo_arc(cr, x, y, r, 0, 2 * M_PI);
  setColour(cr, c);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

void segment(cairo_t* cr, double x0, double y0, double x1, double y1, Colour c, double width) {
  cairo_new_path(cr);
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  setColour(cr, c);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

void drawOverlay(cairo_t* cr, cairo_surface_t* grey, const ReportImage& r, double gain,
                 const Zoom& z) {
  cairo_save(cr);
  cairo_scale(cr, z.s, z.s);
  cairo_set_source_surface(cr, grey, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  const PatternDetection& d = *r.detection;
  for (size_t l = 0; l < d.lines.size(); ++l) {
    const RadialLine& line = d.lines[l];
    const Vec2<double> a = line.point + line.rMin * line.direction;
    const Vec2<double> b = line.point + line.rMax * line.direction;
    segment(cr, z.x(a.x()), z.y(a.y()), z.x(b.x()), z.y(b.y()),
            d.lineEdge[l] >= 0 ? kGreen : kOrange, 1.5);
  }
  for (const DetectedArc& arc : d.arcs) {
    cairo_new_path(cr);
    drawArc(cr, z, arc, d.centre);
    setColour(cr, kBlue);
    cairo_set_line_width(cr, 1.5);
    cairo_stroke(cr);
  }
  circle(cr, z.x(d.markPixel.x()), z.y(d.markPixel.y()), 16.5, kMagenta, 2);
  const double cx = z.x(d.centre.x());
  const double cy = z.y(d.centre.y());
  segment(cr, cx - 6, cy, cx + 6, cy, kMagenta, 2);
  segment(cr, cx, cy - 6, cx, cy + 6, kMagenta, 2);
  const ImageCalibration* c = r.calibration;
  for (size_t k = 0; k < d.points.size(); ++k) {
    const Vec2<double>& p = d.points[k].pixel;
    const bool inlier = !c || (k < c->inlier.size() && c->inlier[k]);
    circle(cr, z.x(p.x()), z.y(p.y()), 3, inlier ? kCyan : kRed, 1.5);
    if (!c || k >= c->residual.size() || !c->residual[k].allFinite()) continue;
    const Vec2<double> q = p + gain * c->residual[k];
    segment(cr, z.x(p.x()), z.y(p.y()), z.x(q.x()), z.y(q.y()), inlier ? kYellow : kRed, 2);
  }
  // Title and legend on the frame's black corners, outside the mirror disc.
  setColour(cr, kWhite);
  drawText(cr, 16, 34, r.name, 24, true);
  std::string stats = std::to_string(d.points.size()) + " calibration points";
  if (c)
    stats += ", " + std::to_string(c->inliers) + " inliers, RMS " + fmt("%.4f", c->rmsPx) + " px";
  drawText(cr, 16, 62, stats, 16, false);
  const struct {
    Colour colour;
    std::string label;
  } legend[] = {{kGreen, "radial lines (identified)"},
                {kOrange, "radial lines not identified"},
                {kBlue, "conics of the curves"},
                {kCyan, "calibration points"},
                {kYellow, "residual x" + fmt("%.0f", gain) + " (projected - observed)"},
                {kRed, "outliers"},
                {kMagenta, "reference mark, image centre"}};
  double y = cairo_image_surface_get_height(grey) * z.s - 7 * 22 - 10;
  for (const auto& entry : legend) {
    segment(cr, 16, y - 5, 40, y - 5, entry.colour, 3);
    setColour(cr, entry.colour);
    drawText(cr, 48, y, entry.label, 15, false);
    y += 22;
  }
}

}  // namespace

Status writeOverlay(const std::string& stem, const ReportImage& r, double gain) {
  // Twice the image size, so that the points and the residual vectors are visible.
  const Zoom z{2};
  cairo_surface_t* grey = greySurface(*r.image);
  const Status written =
      writeDrawing(stem, int(r.image->width() * z.s), int(r.image->height() * z.s),
                   [&](cairo_t* cr) { drawOverlay(cr, grey, r, gain, z); });
  cairo_surface_destroy(grey);
  return written;
}

Status writeResidualPlots(const std::string& dir, const std::vector<ReportImage>& images,
                          double rmsPx) {
  Plot scatter("Residuals (projected - observed) of every inlier", "du (px)",
               "dv (px, negated: up in the chart is up in the image)");
  scatter.setEqualAspect(true);
  Plot byRadius("Residual norm against the distance from the image centre",
                "distance from the image centre (px)", "|residual| (px)");
  for (size_t i = 0; i < images.size(); ++i) {
    const ReportImage& r = images[i];
    std::vector<Vec2<double>> residuals;
    std::vector<Vec2<double>> norms;
    for (size_t k = 0; k < r.detection->points.size(); ++k) {
      if (k >= r.calibration->inlier.size() || !r.calibration->inlier[k]) continue;
      const Vec2<double> e = r.calibration->residual[k];
      residuals.emplace_back(e.x(), -e.y());
      const double radius = (r.detection->points[k].pixel - r.detection->centre).norm();
      norms.emplace_back(radius, e.norm());
    }
    scatter.addPoints(residuals, imageColour(i), Marker::kDot, 4, r.name);
    byRadius.addPoints(norms, imageColour(i), Marker::kDot, 4, r.name);
  }
  // The RMS circle over the points, which would hide it.
  std::vector<Vec2<double>> ring;
  for (int k = 0; k <= 96; ++k) {
    const double a = 2 * M_PI * k / 96;
    ring.emplace_back(rmsPx * std::cos(a), rmsPx * std::sin(a));
  }
  scatter.addLine(ring, kPlotBlack, 2.5, "RMS " + fmt("%.4f", rmsPx) + " px", true);
  const Status first = scatter.write(dir + "/residuals", 900, 760);
  if (!first) return first;
  return byRadius.write(dir + "/residual-norm", 1000, 640);
}

}  // namespace syclop::cli
