// Charts drawn with cairo, written as PNG and SVG.
#include "plot.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "syclop/formats/atomic_file.hpp"

namespace syclop::cli {

namespace {

constexpr double kMarginLeft = 80;
constexpr double kMarginTop = 50;
constexpr double kMarginBottom = 62;
constexpr double kMarginRight = 24;
constexpr double kLegendWidth = 230;
constexpr double kFontPx = 13;

struct Box {
  double x0, x1, y0, y1;            // data bounds
  double left, top, width, height;  // axes box, pixels
  double toX(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double toY(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

// A tick step of 1, 2 or 5 times a power of ten giving about five ticks over `range`.
double tickStep(double range) {
  const double raw = range / 5;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (m * power >= raw) return m * power;
  return 10 * power;
}

}  // namespace

void setColour(cairo_t* cr, Colour c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
}

void drawText(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold,
              double alignX) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - alignX * e.x_advance, y);
  cairo_show_text(cr, s.c_str());
}

namespace {

void marker(cairo_t* cr, Marker m, double x, double y, double size) {
  const double r = size / 2;
  cairo_new_path(cr);  // an arc would otherwise join the current point
  switch (m) {
    case Marker::kDot:
      cairo_arc(cr, x, y, r, 0, 2 * M_PI);
      cairo_fill(cr);
      break;
    case Marker::kCircle:
      cairo_arc(cr, x, y, r, 0, 2 * M_PI);
      cairo_set_line_width(cr, 1.5);
      cairo_stroke(cr);
      break;
    case Marker::kSquare:
      cairo_rectangle(cr, x - r, y - r, size, size);
      cairo_fill(cr);
      break;
    case Marker::kCross:
      cairo_move_to(cr, x - r, y - r);
      cairo_line_to(cr, x + r, y + r);
      cairo_move_to(cr, x - r, y + r);
      cairo_line_to(cr, x + r, y - r);
      cairo_set_line_width(cr, 1.5);
      cairo_stroke(cr);
      break;
  }
}

void arrow(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
  const double len = std::hypot(x1 - x0, y1 - y0);
  if (len < 1e-9) return;
  const double ux = (x1 - x0) / len;
  const double uy = (y1 - y0) / len;
  const double head = std::min(9.0, 0.5 * len + 3);
  cairo_move_to(cr, x1, y1);
  cairo_line_to(cr, x1 - head * ux + 0.45 * head * uy, y1 - head * uy - 0.45 * head * ux);
  cairo_line_to(cr, x1 - head * ux - 0.45 * head * uy, y1 - head * uy + 0.45 * head * ux);
  cairo_close_path(cr);
  cairo_fill(cr);
}

cairo_status_t appendTo(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

namespace {

// A series of `kind` with the fields every kind has; the others keep their defaults.
Plot::Series makeSeries(Plot::Series::Kind kind, std::vector<Vec2<double>> points, Colour colour,
                        double widthPx, std::string label, bool dashed = false,
                        Marker marker = Marker::kDot) {
  Plot::Series s{};
  s.kind = kind;
  s.points = std::move(points);
  s.colour = colour;
  s.widthPx = widthPx;
  s.label = std::move(label);
  s.dashed = dashed;
  s.marker = marker;
  return s;
}

}  // namespace

Plot::Plot(std::string title, std::string xLabel, std::string yLabel)
    : title_(std::move(title)), xLabel_(std::move(xLabel)), yLabel_(std::move(yLabel)) {}

void Plot::addLine(std::vector<Vec2<double>> points, Colour colour, double widthPx,
                   std::string label, bool dashed) {
  series_.push_back(makeSeries(Series::Kind::kLine, std::move(points), colour, widthPx,
                               std::move(label), dashed));
}

void Plot::addSegments(std::vector<std::pair<Vec2<double>, Vec2<double>>> segments, Colour colour,
                       double widthPx, std::string label) {
  Series s = makeSeries(Series::Kind::kSegments, {}, colour, widthPx, std::move(label));
  for (const auto& [a, b] : segments) {
    s.points.push_back(a);
    s.points.push_back(b);
  }
  series_.push_back(std::move(s));
}

void Plot::addArrows(std::vector<std::pair<Vec2<double>, Vec2<double>>> arrows, Colour colour,
                     std::string label) {
  addSegments(std::move(arrows), colour, 1.5, std::move(label));
  series_.back().kind = Series::Kind::kArrows;
}

void Plot::addPoints(std::vector<Vec2<double>> points, Colour colour, Marker m, double sizePx,
                     std::string label) {
  series_.push_back(makeSeries(Series::Kind::kPoints, std::move(points), colour, sizePx,
                               std::move(label), false, m));
}

void Plot::addCells(std::vector<Vec2<double>> centres, double size, Colour colour,
                    std::string label, std::vector<std::string> texts) {
  Series s =
      makeSeries(Series::Kind::kCells, {}, colour, 0, std::move(label), false, Marker::kSquare);
  // The cells' corners, so that the axes take in whole cells.
  for (const Vec2<double>& c : centres) {
    s.points.push_back(c - Vec2<double>(size / 2, size / 2));
    s.points.push_back(c + Vec2<double>(size / 2, size / 2));
  }
  s.cellSize = size;
  s.texts = std::move(texts);
  series_.push_back(std::move(s));
}

// The walls as a floor plan: where the scene's triangles cross the plane z = height (mm).
std::vector<std::pair<Vec2<double>, Vec2<double>>> sliceScene(const Scene& scene, double height) {
  std::vector<std::pair<Vec2<double>, Vec2<double>>> out;
  for (const SceneTriangle& t : scene.triangles) {
    std::vector<Vec2<double>> crossings;
    for (int e = 0; e < 3; ++e) {
      const Vec3<double>& a = scene.vertices[t.v[size_t(e)]];
      const Vec3<double>& b = scene.vertices[t.v[size_t((e + 1) % 3)]];
      if ((a.z() - height) * (b.z() - height) >= 0 || a.z() == b.z()) continue;
      const double f = (height - a.z()) / (b.z() - a.z());
      crossings.push_back((a + f * (b - a)).head<2>());
    }
    if (crossings.size() == 2) out.emplace_back(crossings[0], crossings[1]);
  }
  return out;
}

void Plot::addText(Vec2<double> at, std::string s, Colour colour) {
  texts_.emplace_back(at, std::move(s));
  textColours_.push_back(colour);
}

namespace {

// The whole chart on `cr`, width x height pixels.
void drawPlot(cairo_t* cr, double width, double height, const std::string& title,
              const std::string& xLabel, const std::string& yLabel, const std::string& note,
              bool equalAspect, const std::vector<Plot::Series>& series,
              const std::vector<std::pair<Vec2<double>, std::string>>& texts,
              const std::vector<Colour>& textColours) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const bool legend = std::any_of(series.begin(), series.end(),
                                  [](const Plot::Series& s) { return !s.label.empty(); });
  Box box{};
  box.left = kMarginLeft;
  box.top = kMarginTop;
  box.width = width - kMarginLeft - kMarginRight - (legend ? kLegendWidth : 0);
  box.height = height - kMarginTop - kMarginBottom - (note.empty() ? 0 : 16);
  double x0 = std::numeric_limits<double>::infinity();
  double x1 = -x0;
  double y0 = x0;
  double y1 = -x0;
  const auto include = [&](const Vec2<double>& p) {
    if (!p.allFinite()) return;
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  };
  for (const Plot::Series& s : series)
    for (const Vec2<double>& p : s.points) include(p);
  for (const auto& t : texts) include(t.first);
  if (!(x0 <= x1)) {
    x0 = y0 = 0;
    x1 = y1 = 1;
  }
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y1 = y0 + 1;
  const double padX = 0.05 * (x1 - x0);
  const double padY = 0.05 * (y1 - y0);
  box.x0 = x0 - padX;
  box.x1 = x1 + padX;
  box.y0 = y0 - padY;
  box.y1 = y1 + padY;
  if (equalAspect) {
    // One scale for both axes: widen the range of the axis that would be stretched.
    const double sx = box.width / (box.x1 - box.x0);
    const double sy = box.height / (box.y1 - box.y0);
    if (sx > sy) {
      const double grow = (box.width / sy - (box.x1 - box.x0)) / 2;
      box.x0 -= grow;
      box.x1 += grow;
    } else {
      const double grow = (box.height / sx - (box.y1 - box.y0)) / 2;
      box.y0 -= grow;
      box.y1 += grow;
    }
  }

  // Grid, ticks and their labels.
  cairo_set_line_width(cr, 1);
  char label[64];
  const double stepX = tickStep(box.x1 - box.x0);
  for (double x = std::ceil(box.x0 / stepX) * stepX; x <= box.x1; x += stepX) {
    cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
    cairo_move_to(cr, box.toX(x), box.top);
    cairo_line_to(cr, box.toX(x), box.top + box.height);
    cairo_stroke(cr);
    std::snprintf(label, sizeof label, "%g", std::abs(x) < 1e-9 * stepX ? 0.0 : x);
    setColour(cr, kPlotBlack);
    drawText(cr, box.toX(x), box.top + box.height + 18, label, kFontPx - 1, false, 0.5);
  }
  const double stepY = tickStep(box.y1 - box.y0);
  for (double y = std::ceil(box.y0 / stepY) * stepY; y <= box.y1; y += stepY) {
    cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
    cairo_move_to(cr, box.left, box.toY(y));
    cairo_line_to(cr, box.left + box.width, box.toY(y));
    cairo_stroke(cr);
    std::snprintf(label, sizeof label, "%g", std::abs(y) < 1e-9 * stepY ? 0.0 : y);
    setColour(cr, kPlotBlack);
    drawText(cr, box.left - 6, box.toY(y) + 4, label, kFontPx - 1, false, 1);
  }
  setColour(cr, kPlotBlack);
  cairo_rectangle(cr, box.left, box.top, box.width, box.height);
  cairo_stroke(cr);
  drawText(cr, box.left + box.width / 2, 30, title, kFontPx + 4, true, 0.5);
  drawText(cr, box.left + box.width / 2, box.top + box.height + 42, xLabel, kFontPx, false, 0.5);
  cairo_save(cr);
  cairo_translate(cr, 22, box.top + box.height / 2);
  cairo_rotate(cr, -M_PI / 2);
  drawText(cr, 0, 0, yLabel, kFontPx, false, 0.5);
  cairo_restore(cr);
  if (!note.empty()) {
    setColour(cr, kPlotGrey);
    drawText(cr, box.left, height - 10, note, kFontPx - 2, false);
  }

  // The data, clipped to the axes box.
  cairo_save(cr);
  cairo_rectangle(cr, box.left, box.top, box.width, box.height);
  cairo_clip(cr);
  for (const Plot::Series& s : series) {
    setColour(cr, s.colour);
    cairo_set_line_width(cr, s.widthPx);
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    switch (s.kind) {
      case Plot::Series::Kind::kLine:
        for (size_t i = 0; i < s.points.size(); ++i) {
          const double px = box.toX(s.points[i].x());
          const double py = box.toY(s.points[i].y());
          if (i == 0)
            cairo_move_to(cr, px, py);
          else
            cairo_line_to(cr, px, py);
        }
        cairo_stroke(cr);
        break;
      case Plot::Series::Kind::kSegments:
        for (size_t i = 0; i + 1 < s.points.size(); i += 2) {
          cairo_move_to(cr, box.toX(s.points[i].x()), box.toY(s.points[i].y()));
          cairo_line_to(cr, box.toX(s.points[i + 1].x()), box.toY(s.points[i + 1].y()));
        }
        cairo_stroke(cr);
        break;
      case Plot::Series::Kind::kArrows:
        for (size_t i = 0; i + 1 < s.points.size(); i += 2)
          arrow(cr, box.toX(s.points[i].x()), box.toY(s.points[i].y()),
                box.toX(s.points[i + 1].x()), box.toY(s.points[i + 1].y()));
        break;
      case Plot::Series::Kind::kPoints:
        for (const Vec2<double>& p : s.points)
          if (p.allFinite()) marker(cr, s.marker, box.toX(p.x()), box.toY(p.y()), s.widthPx);
        break;
      case Plot::Series::Kind::kCells: {
        const double sidePx = std::abs(box.toX(s.cellSize) - box.toX(0));
        for (size_t i = 0; i + 1 < s.points.size(); i += 2) {
          const double x = box.toX(s.points[i].x());
          const double y = box.toY(s.points[i + 1].y());
          setColour(cr, s.colour);
          cairo_rectangle(cr, x, y, sidePx, sidePx);
          cairo_fill(cr);
          if (i / 2 < s.texts.size() && sidePx >= 12) {
            setColour(cr, kPlotBlack);
            drawText(cr, x + sidePx / 2, y + sidePx / 2 + 0.18 * sidePx, s.texts[i / 2],
                     std::min(11.0, 0.5 * sidePx), false, 0.5);
          }
        }
        break;
      }
    }
  }
  cairo_set_dash(cr, nullptr, 0, 0);
  for (size_t i = 0; i < texts.size(); ++i) {
    setColour(cr, textColours[i]);
    drawText(cr, box.toX(texts[i].first.x()) + 5, box.toY(texts[i].first.y()) - 5, texts[i].second,
             kFontPx - 2, false);
  }
  cairo_restore(cr);

  // The legend, right of the axes.
  if (!legend) return;
  double y = box.top + 8;
  const double x = box.left + box.width + 16;
  for (const Plot::Series& s : series) {
    if (s.label.empty()) continue;
    setColour(cr, s.colour);
    cairo_set_line_width(cr, std::max(1.5, s.widthPx));
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    if (s.kind == Plot::Series::Kind::kCells) {
      cairo_rectangle(cr, x + 4, y - 2, 16, 16);
      cairo_fill(cr);
    } else if (s.kind == Plot::Series::Kind::kPoints) {
      marker(cr, s.marker, x + 12, y + 6, s.widthPx);
    } else if (s.kind == Plot::Series::Kind::kArrows) {
      cairo_set_line_width(cr, 1.5);
      arrow(cr, x, y + 6, x + 26, y + 6);
    } else {
      cairo_move_to(cr, x, y + 6);
      cairo_line_to(cr, x + 26, y + 6);
      cairo_stroke(cr);
    }
    cairo_set_dash(cr, nullptr, 0, 0);
    setColour(cr, kPlotBlack);
    drawText(cr, x + 34, y + 10, s.label, kFontPx - 1, false);
    y += 22;
  }
}

}  // namespace

Status writeDrawing(const std::string& stem, int widthPx, int heightPx,
                    const std::function<void(cairo_t*)>& draw) {
  std::string png;
  std::string svg;
  {
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, widthPx, heightPx);
    cairo_t* cr = cairo_create(surface);
    draw(cr);
    const cairo_status_t drawn = cairo_status(cr);
    cairo_destroy(cr);
    const cairo_status_t encoded = drawn == CAIRO_STATUS_SUCCESS
                                       ? cairo_surface_write_to_png_stream(surface, appendTo, &png)
                                       : drawn;
    cairo_surface_destroy(surface);
    if (encoded != CAIRO_STATUS_SUCCESS)
      return Error{stem + ".png: cannot draw (" + std::string(cairo_status_to_string(encoded)) +
                   ")"};
  }
  {
    cairo_surface_t* surface =
        cairo_svg_surface_create_for_stream(appendTo, &svg, widthPx, heightPx);
    cairo_t* cr = cairo_create(surface);
    draw(cr);
    const cairo_status_t drawn = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(surface);
    const cairo_status_t finished = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (drawn != CAIRO_STATUS_SUCCESS || finished != CAIRO_STATUS_SUCCESS)
      return Error{stem + ".svg: cannot draw"};
  }
  const Status pngWritten = writeFileAtomically(stem + ".png", png);
  if (!pngWritten) return pngWritten;
  return writeFileAtomically(stem + ".svg", svg);
}

Status Plot::write(const std::string& stem, int widthPx, int heightPx) const {
  return writeDrawing(stem, widthPx, heightPx, [&](cairo_t* cr) {
    drawPlot(cr, widthPx, heightPx, title_, xLabel_, yLabel_, note_, equalAspect_, series_, texts_,
             textColours_);
  });
}

}  // namespace syclop::cli
