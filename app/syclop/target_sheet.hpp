// Printable landmark targets: each landmark's 2x2 checker at true size on PDF pages (cairo),
// tiled over several pages when it does not fit on one.
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop::cli {

// A sheet of paper, portrait (mm).
struct Paper {
  std::string name;  // as printed on the page, e.g. "A4"
  double widthMm = 0;
  double heightMm = 0;
};

// "a4", "a3" or "letter" (any case); nullptr for anything else.
const Paper* findPaper(const std::string& name);
inline constexpr const char* kPaperNames = "a4, a3, letter";

// One landmark to print: its square (mm, one of the four) and the line saying where the size
// came from.
struct TargetSpec {
  Landmark landmark;
  double squareWidthMm = 0;
  double squareHeightMm = 0;
  std::string sizeSource;
};

// One page of a target. The target's frame: mm, origin at the top-left of the target grown by
// the mark margin on every side (room for the cut and alignment marks), x right, y down; the
// tile shows the window [x0, x0 + width] x [y0, y0 + height] of it. Neighbouring windows
// overlap by kTileOverlapMm.
struct TargetTile {
  int row = 0;
  int col = 0;
  int rows = 1;
  int cols = 1;
  bool landscape = false;
  double x0 = 0;
  double y0 = 0;
  double width = 0;
  double height = 0;
};

inline constexpr double kTileOverlapMm = 10;

// The pages of one target, row by row: the whole target with its marks on one page when it
// fits (portrait first, then landscape), else the orientation that needs the fewest pages.
std::vector<TargetTile> tileTarget(const Paper& paper, double squareWidthMm, double squareHeightMm);

// The document: every target's pages in the order given, titled with `title`. Fails only
// when cairo does; `pages` receives the page count.
Result<std::string> drawTargetsPdf(const std::vector<TargetSpec>& targets, const Paper& paper,
                                   const std::string& title, int* pages);

}  // namespace syclop::cli
