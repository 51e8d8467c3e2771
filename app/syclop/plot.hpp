// Charts of the host tools, drawn with cairo: one axes box with a title, axis labels, ticks and
// a legend beside it (never over the data), written as PNG and as SVG.
#pragma once

#include <cairo.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/core/scene.hpp"
#include "syclop/algo/core/types.hpp"

namespace syclop::cli {

struct Colour {
  double r = 0;
  double g = 0;
  double b = 0;
};

inline constexpr Colour kPlotBlack{0, 0, 0};
inline constexpr Colour kPlotGrey{0.55, 0.55, 0.55};
inline constexpr Colour kPlotBlue{0.12, 0.38, 0.75};
inline constexpr Colour kPlotOrange{0.92, 0.5, 0.05};
inline constexpr Colour kPlotGreen{0.15, 0.6, 0.25};
inline constexpr Colour kPlotRed{0.8, 0.12, 0.12};

enum class Marker { kDot, kCircle, kSquare, kCross };

class Plot {
 public:
  Plot(std::string title, std::string xLabel, std::string yLabel);

  // Data units on both axes drawn the same length (a floor plan).
  void setEqualAspect(bool equal) { equalAspect_ = equal; }

  // A polyline through `points` (data units).
  void addLine(std::vector<Vec2<double>> points, Colour colour, double widthPx, std::string label,
               bool dashed = false);
  // Separate segments, one style (walls, residual vectors).
  void addSegments(std::vector<std::pair<Vec2<double>, Vec2<double>>> segments, Colour colour,
                   double widthPx, std::string label);
  // Arrows from first to second (data units), heads sized in pixels.
  void addArrows(std::vector<std::pair<Vec2<double>, Vec2<double>>> arrows, Colour colour,
                 std::string label);
  void addPoints(std::vector<Vec2<double>> points, Colour colour, Marker marker, double sizePx,
                 std::string label);
  // Filled squares of side `size` (data units) centred on `centres`, drawn where they come in
  // the order of the series (add them first to have them under the rest); `texts`, if given,
  // one per cell, written small in its middle.
  void addCells(std::vector<Vec2<double>> centres, double size, Colour colour, std::string label,
                std::vector<std::string> texts = {});
  // A text at a data position, drawn a few pixels right of it.
  void addText(Vec2<double> at, std::string text, Colour colour = kPlotBlack);
  // A line of small print under the chart.
  void setNote(std::string note) { note_ = std::move(note); }

  // Writes `stem`.png and `stem`.svg (each through a temporary renamed into place).
  Status write(const std::string& stem, int widthPx = 1000, int heightPx = 700) const;

  struct Series {
    enum class Kind { kLine, kSegments, kArrows, kPoints, kCells } kind;
    std::vector<Vec2<double>> points;  // kLine, kPoints; segment ends in pairs otherwise
    Colour colour;
    double widthPx;
    std::string label;
    bool dashed = false;
    Marker marker = Marker::kDot;
    double cellSize = 0;             // kCells, data units
    std::vector<std::string> texts;  // kCells, one per cell or none
  };

 private:
  std::string title_, xLabel_, yLabel_, note_;
  bool equalAspect_ = false;
  std::vector<Series> series_;
  std::vector<std::pair<Vec2<double>, std::string>> texts_;
  std::vector<Colour> textColours_;
};

// The walls as a floor plan: where the scene's triangles cross the plane z = height (mm).
std::vector<std::pair<Vec2<double>, Vec2<double>>> sliceScene(const Scene& scene, double height);

void setColour(cairo_t* cr, Colour c);
// `s` at (x, y) pixels (its baseline), `alignX` 0 for left, 0.5 centred, 1 right-aligned.
void drawText(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold,
              double alignX = 0);

// Runs `draw` on a PNG and on an SVG surface of widthPx x heightPx and writes `stem`.png and
// `stem`.svg, each through a temporary renamed into place.
Status writeDrawing(const std::string& stem, int widthPx, int heightPx,
                    const std::function<void(cairo_t*)>& draw);

}  // namespace syclop::cli
