// Reads back what a PDF draws, for tests: each page's size and its black filled rectangles
// (with the clip they are drawn under), from the page's Flate-compressed content stream.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace syclop::test {

// PDF points, page space (origin at the lower-left corner, y up).
struct PdfRect {
  double x0 = 0;
  double y0 = 0;
  double x1 = 0;
  double y1 = 0;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
};

struct PdfFill {
  PdfRect rect;
  std::optional<PdfRect> clip;  // the rectangular clip in force, if any
};

struct PdfPage {
  double width = 0;  // points, from the MediaBox
  double height = 0;
  std::vector<PdfFill> blackRectangles;  // axis-aligned rectangles filled in black
};

// The pages in order (the page tree's /Kids); empty when the text is not such a PDF.
// Understands what cairo writes: one page tree, one content stream per page, `re` and m/l/h
// paths, `cm`, `q`/`Q`, `rg`/`g` fill colours and `W n` clips.
std::vector<PdfPage> readPdfPages(const std::string& pdf);

inline constexpr double kMmPerPoint = 25.4 / 72;

}  // namespace syclop::test
