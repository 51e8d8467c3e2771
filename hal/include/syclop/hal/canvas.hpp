// A small RGB raster canvas for reports and plots (lines, markers, 5x7 text) and its PNG writer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "syclop/algo/image.hpp"
#include "syclop/hal/result.hpp"

namespace syclop {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

class Canvas {
 public:
  Canvas(int width, int height, Rgb background = {255, 255, 255});
  // A grey image as the background (for overlays on frames).
  explicit Canvas(const Image& grey);

  int width() const { return width_; }
  int height() const { return height_; }
  void set(int x, int y, Rgb c);
  // Pixel coordinates, image frame; thickness in pixels.
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void circle(double cx, double cy, double r, Rgb c);  // outline
  void disc(double cx, double cy, double r, Rgb c);    // filled
  void cross(double cx, double cy, double r, Rgb c);
  // Text in a 5x7 font scaled by `scale`, top-left at (x, y). Characters outside the font
  // (printable ASCII 32..126 is covered) are drawn as '?'.
  void text(int x, int y, const std::string& s, Rgb c, int scale = 2);
  static int textWidth(const std::string& s, int scale = 2) { return int(s.size()) * 6 * scale; }

  // Writes an 8-bit RGB PNG atomically (temporary file + rename).
  Status writePng(const std::string& path) const;

 private:
  int width_, height_;
  std::vector<std::uint8_t> rgb_;
};

}  // namespace syclop
