// Printable landmark targets: page layout, tiling and the cairo drawing of every page.
#include "target_sheet.hpp"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>

namespace syclop::cli {

namespace {

constexpr double kPointsPerMm = 72 / 25.4;
constexpr double kPageMarginMm = 8;  // kept clear: most printers cannot print the edge
constexpr double kHeaderMm = 20;     // up to four lines of text above the target
constexpr double kFooterMm = 16;     // the up arrow, the scale bar and the paper's name
constexpr double kMarkMarginMm = 8;  // round the target, for the cut and alignment marks
constexpr double kMarkGapMm = 1.5;   // between the target's edge and a mark
constexpr double kMarkLengthMm = 5.5;
constexpr double kThinLineMm = 0.2;
constexpr double kScaleBarMm = 100;

const Paper kPapers[] = {{"A4", 210, 297}, {"A3", 297, 420}, {"Letter", 215.9, 279.4}};

// Where things go on a page (mm, origin at the top-left corner, y down).
struct PageLayout {
  double width = 0;
  double height = 0;
  double contentX = 0;  // the area the target's window is centred in
  double contentY = 0;
  double contentWidth = 0;
  double contentHeight = 0;
};

PageLayout pageLayout(const Paper& paper, bool landscape) {
  PageLayout l;
  l.width = landscape ? paper.heightMm : paper.widthMm;
  l.height = landscape ? paper.widthMm : paper.heightMm;
  l.contentX = kPageMarginMm;
  l.contentY = kPageMarginMm + kHeaderMm;
  l.contentWidth = l.width - 2 * kPageMarginMm;
  l.contentHeight = l.height - 2 * kPageMarginMm - kHeaderMm - kFooterMm;
  return l;
}

// Windows of `available` overlapping by kTileOverlapMm that cover `length`.
int tilesAlong(double length, double available) {
  if (length <= available) return 1;
  return int(std::ceil((length - kTileOverlapMm) / (available - kTileOverlapMm)));
}

std::string mm(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", v);
  return text;
}

void showText(cairo_t* cr, double x, double baseline, double sizeMm, bool bold,
              const std::string& text) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, sizeMm);
  cairo_move_to(cr, x, baseline);
  cairo_show_text(cr, text.c_str());
}

void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
}

// The checker in the target's own frame (mm, origin at its top-left corner, y down): seen from
// the front, the top-left and bottom-right squares are black (board/maps/generate.py's
// unflipped target); the landmark point is the corner they share. One fill of both, so that a
// tile's page holds the whole checker, cut only by the tile's clip.
void drawChecker(cairo_t* cr, double w, double h) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, 0, 0, w, h);
  cairo_rectangle(cr, w, h, w, h);
  cairo_fill(cr);
}

// Crop marks at the four corners and the centre lines continued outside the target, all
// kMarkGapMm clear of its edge so that cutting along them leaves no mark on the target.
void drawMarks(cairo_t* cr, double w, double h) {
  const double reach = kMarkGapMm + kMarkLengthMm;
  for (const double cx : {0.0, 2 * w}) {
    for (const double cy : {0.0, 2 * h}) {
      const double sx = cx == 0 ? -1 : 1;
      const double sy = cy == 0 ? -1 : 1;
      line(cr, cx + sx * kMarkGapMm, cy, cx + sx * reach, cy);
      line(cr, cx, cy + sy * kMarkGapMm, cx, cy + sy * reach);
    }
  }
  line(cr, w, -kMarkGapMm, w, -reach);
  line(cr, w, 2 * h + kMarkGapMm, w, 2 * h + reach);
  line(cr, -kMarkGapMm, h, -reach, h);
  line(cr, 2 * w + kMarkGapMm, h, 2 * w + reach, h);
  cairo_set_line_width(cr, kThinLineMm);
  cairo_stroke(cr);
}

// On a tiled target, the window's inner edges: a solid line where this tile is cut (its left
// and top edges) and a dashed one where the next tile's cut edge is laid (kTileOverlapMm in from
// its right and bottom edges). Grey, to show on black and on white.
void drawOverlapMarks(cairo_t* cr, const TargetTile& t, double left, double top) {
  const double right = left + t.width;
  const double bottom = top + t.height;
  cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
  cairo_set_line_width(cr, kThinLineMm);
  if (t.col > 0) line(cr, left, top, left, bottom);
  if (t.row > 0) line(cr, left, top, right, top);
  cairo_stroke(cr);
  const double dash[] = {2.0, 1.5};
  cairo_set_dash(cr, dash, 2, 0);
  if (t.col + 1 < t.cols) line(cr, right - kTileOverlapMm, top, right - kTileOverlapMm, bottom);
  if (t.row + 1 < t.rows) line(cr, left, bottom - kTileOverlapMm, right, bottom - kTileOverlapMm);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
}

void drawHeader(cairo_t* cr, const TargetSpec& target, const TargetTile& tile) {
  const Landmark& lm = target.landmark;
  cairo_set_source_rgb(cr, 0, 0, 0);
  showText(cr, kPageMarginMm, kPageMarginMm + 5, 5, true,
           "Landmark " + std::to_string(lm.id) + ": centre " + mm(lm.position.z()) +
               " mm above the floor");
  showText(cr, kPageMarginMm, kPageMarginMm + 9.5, 3, false,
           "squares " + mm(target.squareWidthMm) + " x " + mm(target.squareHeightMm) +
               " mm; landmark at x " + mm(lm.position.x()) + ", y " + mm(lm.position.y()) + " mm");
  showText(cr, kPageMarginMm, kPageMarginMm + 13.5, 3, false, target.sizeSource);
  if (tile.rows * tile.cols > 1)
    showText(cr, kPageMarginMm, kPageMarginMm + 17.5, 3, true,
             "tile row " + std::to_string(tile.row + 1) + " of " + std::to_string(tile.rows) +
                 ", column " + std::to_string(tile.col + 1) + " of " + std::to_string(tile.cols) +
                 ": cut on the solid line, lay it on the dashed line of the tile before");
}

// The up arrow, a scale bar with 10 mm ticks to check the printer's scale, the paper's name.
void drawFooter(cairo_t* cr, const PageLayout& page, const Paper& paper, bool landscape) {
  const double top = page.height - kPageMarginMm - kFooterMm;
  const double arrowX = kPageMarginMm + 3;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, arrowX, top + 1);
  cairo_line_to(cr, arrowX - 2.5, top + 5);
  cairo_line_to(cr, arrowX + 2.5, top + 5);
  cairo_close_path(cr);
  cairo_fill(cr);
  line(cr, arrowX, top + 5, arrowX, top + 15);
  cairo_set_line_width(cr, 0.8);
  cairo_stroke(cr);
  showText(cr, arrowX + 5, top + 7, 4, true, "UP");
  showText(cr, arrowX + 5, top + 11.5, 2.5, false, "this side up");

  const double barX = kPageMarginMm + 40;
  const double barY = top + 7;
  line(cr, barX, barY, barX + kScaleBarMm, barY);
  for (int k = 0; k <= 10; ++k) {
    const double tick = k % 5 == 0 ? 2.5 : 1.2;
    line(cr, barX + 10 * k, barY, barX + 10 * k, barY - tick);
  }
  cairo_set_line_width(cr, kThinLineMm);
  cairo_stroke(cr);
  showText(cr, barX, barY + 4.5, 2.5, false,
           "100 mm: print at 100 % (no fit to page) and measure this bar");

  const std::string name = paper.name + (landscape ? " landscape" : " portrait");
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 3);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, name.c_str(), &extents);
  showText(cr, page.width - kPageMarginMm - extents.x_advance, barY, 3, false, name);
}

void drawPage(cairo_t* cr, const Paper& paper, const TargetSpec& target, const TargetTile& tile) {
  const PageLayout page = pageLayout(paper, tile.landscape);
  const double left = page.contentX + (page.contentWidth - tile.width) / 2;
  const double top = page.contentY + (page.contentHeight - tile.height) / 2;
  cairo_save(cr);
  cairo_scale(cr, kPointsPerMm, kPointsPerMm);

  cairo_save(cr);
  cairo_rectangle(cr, left, top, tile.width, tile.height);
  cairo_clip(cr);
  cairo_translate(cr, left - tile.x0 + kMarkMarginMm, top - tile.y0 + kMarkMarginMm);
  drawChecker(cr, target.squareWidthMm, target.squareHeightMm);
  drawMarks(cr, target.squareWidthMm, target.squareHeightMm);
  cairo_restore(cr);

  if (tile.rows * tile.cols > 1) drawOverlapMarks(cr, tile, left, top);
  drawHeader(cr, target, tile);
  drawFooter(cr, page, paper, tile.landscape);
  cairo_restore(cr);
}

cairo_status_t appendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

const Paper* findPaper(const std::string& name) {
  const auto lowercase = [](std::string text) {
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
  };
  for (const Paper& p : kPapers)
    if (lowercase(p.name) == lowercase(name)) return &p;
  return nullptr;
}

std::vector<TargetTile> tileTarget(const Paper& paper, double squareWidthMm,
                                   double squareHeightMm) {
  const double width = 2 * squareWidthMm + 2 * kMarkMarginMm;
  const double height = 2 * squareHeightMm + 2 * kMarkMarginMm;
  TargetTile shape;
  for (const bool landscape : {false, true}) {
    const PageLayout page = pageLayout(paper, landscape);
    const int cols = tilesAlong(width, page.contentWidth);
    const int rows = tilesAlong(height, page.contentHeight);
    if (!landscape || rows * cols < shape.rows * shape.cols) {
      shape.rows = rows;
      shape.cols = cols;
      shape.landscape = landscape;
    }
  }
  const PageLayout page = pageLayout(paper, shape.landscape);
  std::vector<TargetTile> tiles;
  for (int r = 0; r < shape.rows; ++r) {
    for (int c = 0; c < shape.cols; ++c) {
      TargetTile t = shape;
      t.row = r;
      t.col = c;
      t.x0 = c * (page.contentWidth - kTileOverlapMm);
      t.y0 = r * (page.contentHeight - kTileOverlapMm);
      t.width = std::min(page.contentWidth, width - t.x0);
      t.height = std::min(page.contentHeight, height - t.y0);
      tiles.push_back(t);
    }
  }
  return tiles;
}

Result<std::string> drawTargetsPdf(const std::vector<TargetSpec>& targets, const Paper& paper,
                                   const std::string& title, int* pages) {
  std::string pdf;
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_pdf_surface_create_for_stream(appendToString, &pdf, paper.widthMm * kPointsPerMm,
                                          paper.heightMm * kPointsPerMm),
      cairo_surface_destroy);
  cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_TITLE, title.c_str());
  cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATOR, "syclop targets");
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()), cairo_destroy);
  *pages = 0;
  for (const TargetSpec& target : targets) {
    for (const TargetTile& tile : tileTarget(paper, target.squareWidthMm, target.squareHeightMm)) {
      const PageLayout page = pageLayout(paper, tile.landscape);
      cairo_pdf_surface_set_size(surface.get(), page.width * kPointsPerMm,
                                 page.height * kPointsPerMm);
      drawPage(cr.get(), paper, target, tile);
      cairo_show_page(cr.get());
      ++*pages;
    }
  }
  cr.reset();
  cairo_surface_finish(surface.get());
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS)
    return Error{std::string("drawing the PDF: ") + cairo_status_to_string(status)};
  return pdf;
}

}  // namespace syclop::cli
