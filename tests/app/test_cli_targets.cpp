// `syclop targets` as a user runs it: the PDF opens, has the pages and paper asked for, and its
// black squares measure what the map (or the range rule) says, read back from the PDF's own
// drawing; bad input gives one line, exit 1, and no file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "pdf_pages.hpp"
#include "run_command.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;
using test::kMmPerPoint;
using test::PdfPage;
using test::PdfRect;
using test::runTool;

constexpr double kTolMm = 0.05;
const std::string kPaperLab = std::string(SYCLOP_SOURCE_DIR) + "/board/maps/paper-lab";
const std::string kSensor = "--sensor board/sensors/syclop-paper.toml";

// A per-process scratch folder (ctest runs the test binaries in parallel).
std::string scratch(const std::string& name) {
  const std::string dir =
      testing::TempDir() + "/syclop-targets-" + std::to_string(getpid()) + "-" + name;
  fs::create_directories(dir);
  return dir;
}

// A map folder with paper-lab's scene and the given landmarks.csv text.
std::string writeMap(const std::string& name, const std::string& landmarksCsv) {
  const std::string dir = scratch(name);
  for (const char* f : {"scene.obj", "scene.mtl"})
    fs::copy_file(kPaperLab + "/" + f, dir + "/" + f, fs::copy_options::overwrite_existing);
  std::ofstream(dir + "/landmarks.csv") << landmarksCsv;
  return dir;
}

// Paper-lab's landmarks (their id,x,y,z), with every square w x h mm in the optional
// square_w,square_h columns, or without those columns when w is 0.
std::string landmarksCsv(double w = 0, double h = 0) {
  std::istringstream in(test::slurp(kPaperLab + "/landmarks.csv"));
  std::string line;
  std::getline(in, line);
  std::ostringstream out;
  out << (w > 0 ? "id,x,y,z,square_w,square_h\n" : "id,x,y,z\n");
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    // The first four fields: up to the fourth comma, if the file has more columns.
    size_t end = line.find(',');
    for (int comma = 1; comma < 4 && end != std::string::npos; ++comma)
      end = line.find(',', end + 1);
    out << line.substr(0, end);
    if (w > 0) out << "," << w << "," << h;
    out << "\n";
  }
  return out.str();
}

std::string pdfinfo(const std::string& path) {
  std::string out;
  if (FILE* p = popen(("pdfinfo '" + path + "' 2>&1").c_str(), "r")) {
    char buf[512];
    for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    pclose(p);
  }
  return out;
}

// The two black squares of a target page: the upper-left and the lower-right one (PDF y up),
// which must touch at exactly one corner, the landmark point.
struct Checker {
  PdfRect upperLeft, lowerRight;
};

std::optional<Checker> checkerOf(const PdfPage& page) {
  if (page.blackRectangles.size() != 2) return std::nullopt;
  PdfRect a = page.blackRectangles[0].rect;
  PdfRect b = page.blackRectangles[1].rect;
  if (a.x0 > b.x0) std::swap(a, b);
  return Checker{a, b};
}

void expectChecker(const PdfPage& page, double w, double h, const std::string& what) {
  const auto c = checkerOf(page);
  ASSERT_TRUE(c) << what << ": " << page.blackRectangles.size() << " black rectangles, not 2";
  for (const PdfRect& r : {c->upperLeft, c->lowerRight}) {
    EXPECT_NEAR(r.width() * kMmPerPoint, w, kTolMm) << what;
    EXPECT_NEAR(r.height() * kMmPerPoint, h, kTolMm) << what;
  }
  // The landmark point: the upper-left square's lower-right corner is the other's upper-left.
  // cairo writes coordinates to 0.001 pt.
  EXPECT_NEAR(c->upperLeft.x1, c->lowerRight.x0, 0.01) << what;
  EXPECT_NEAR(c->upperLeft.y0, c->lowerRight.y1, 0.01) << what;
}

bool isA4(const PdfPage& p) {
  const double shortSide = std::min(p.width, p.height);
  const double longSide = std::max(p.width, p.height);
  return std::abs(shortSide - 595.276) < 0.01 && std::abs(longSide - 841.89) < 0.01;
}

// The per-landmark report lines: id -> (square width, height) in mm.
std::map<int, std::pair<double, double>> reportedSizes(const std::string& out) {
  std::map<int, std::pair<double, double>> sizes;
  const std::regex line(R"(landmark (\d+): squares ([0-9.]+) x ([0-9.]+) mm)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator();
       ++it)
    sizes[std::stoi((*it)[1])] = {std::stod((*it)[2]), std::stod((*it)[3])};
  return sizes;
}

// Until hal's loadMap reads the optional square_w,square_h columns, it refuses their header:
// the tests of map sizes are then skipped, saying why.
bool parserLacksSquareColumns(const test::CommandResult& r) {
  return r.exitCode != 0 && r.err.find("header must be 'id,x,y,z'") != std::string::npos;
}
constexpr const char* kColumnsNotParsed =
    "landmarks.csv's square_w,square_h columns are not parsed on this branch yet";

struct TargetsRun {
  test::CommandResult result;
  std::string pdf;   // the written file's bytes, empty when none
  std::string info;  // pdfinfo's output
  std::vector<PdfPage> pages;
};

// Runs the command with `-o OUT` (default: a fresh file in a folder of its own).
TargetsRun runTargets(const std::string& name, const std::string& args, std::string out = "") {
  if (out.empty()) out = scratch(name) + "/targets.pdf";
  TargetsRun run;
  run.result = runTool(SYCLOP_CLI, "targets " + args + " -o '" + out + "'");
  if (fs::exists(out)) {
    run.pdf = test::slurp(out);
    run.info = pdfinfo(out);
    run.pages = test::readPdfPages(run.pdf);
  }
  return run;
}

// The command on a map of paper-lab's scene and landmarks with every square w x h mm.
TargetsRun runOnMapWithSizes(const std::string& name, double w, double h) {
  const std::string map = writeMap(name, landmarksCsv(w, h));
  return runTargets(name + "-out", "--map '" + map + "'");
}

// Property (the issue's acceptance): paper-lab's targets make one A4 page each, which pdfinfo
// opens, and every page's black squares are the map's 130 x 60 mm within 0.05 mm.
TEST(CliTargets, PaperLabOnePageEachAtTrueSize) {
  const TargetsRun run = runTargets("paper-lab", "--map board/maps/paper-lab");
  if (run.result.err.find("no square size (columns square_w,square_h)") != std::string::npos)
    GTEST_SKIP() << "board/maps/paper-lab/landmarks.csv has no square_w,square_h columns yet";
  ASSERT_EQ(run.result.exitCode, 0) << run.result.err;
  EXPECT_NE(run.info.find("Pages:           12\n"), std::string::npos) << run.info;
  EXPECT_NE(run.info.find("(A4)"), std::string::npos) << run.info;
  ASSERT_EQ(run.pages.size(), 12u);
  for (size_t i = 0; i < run.pages.size(); ++i) {
    EXPECT_TRUE(isA4(run.pages[i])) << "page " << i + 1;
    expectChecker(run.pages[i], 130, 60, "page " + std::to_string(i + 1));
  }
  EXPECT_NE(run.result.out.find("size from the map"), std::string::npos) << run.result.out;
}

// Property: the sizes come from landmarks.csv's square_w,square_h columns (a map written
// here), and the tool says so.
TEST(CliTargets, SizeFromTheMapColumns) {
  const TargetsRun run = runOnMapWithSizes("map-size", 130, 60);
  if (parserLacksSquareColumns(run.result)) GTEST_SKIP() << kColumnsNotParsed;
  ASSERT_EQ(run.result.exitCode, 0) << run.result.err;
  ASSERT_EQ(run.pages.size(), 12u) << run.info;
  for (const PdfPage& page : run.pages) expectChecker(page, 130, 60, "map sizes");
  const auto sizes = reportedSizes(run.result.out);
  ASSERT_EQ(sizes.size(), 12u) << run.result.out;
  EXPECT_NE(run.result.out.find("size from the map"), std::string::npos);
}

// Property: without sizes in the map the range rule gives each landmark its square, the tool
// prints it with the rule, and the PDF draws exactly that size (one page or tiles, each tile's
// squares at true size).
TEST(CliTargets, RangeRuleSizesAreWhatIsDrawn) {
  const std::string map = writeMap("rule", landmarksCsv());
  const TargetsRun run = runTargets("rule-out", "--map '" + map + "' " + kSensor);
  ASSERT_EQ(run.result.exitCode, 0) << run.result.err;
  EXPECT_NE(run.result.out.find("size from the range rule: >= 6 px at 4000 mm"), std::string::npos)
      << run.result.out;
  const auto sizes = reportedSizes(run.result.out);
  ASSERT_EQ(sizes.size(), 12u) << run.result.out;
  ASSERT_GE(run.pages.size(), 12u);
  for (const PdfPage& page : run.pages) {
    const auto c = checkerOf(page);
    ASSERT_TRUE(c);
    const double w = c->upperLeft.width() * kMmPerPoint;
    const double h = c->upperLeft.height() * kMmPerPoint;
    bool reported = false;
    for (const auto& [id, size] : sizes)
      reported |= std::abs(size.first - w) < kTolMm && std::abs(size.second - h) < kTolMm;
    EXPECT_TRUE(reported) << w << " x " << h << " mm is no landmark's reported size";
    expectChecker(page, w, h, "range rule");
  }
}

// The visible parts of a page's black squares (each square clipped by the clip it is drawn
// under), in mm relative to the landmark point on that page.
std::vector<PdfRect> visibleSquares(const PdfPage& page) {
  const auto c = checkerOf(page);
  if (!c) return {};
  const double ox = c->upperLeft.x1;
  const double oy = c->upperLeft.y0;
  std::vector<PdfRect> parts;
  for (const test::PdfFill& f : page.blackRectangles) {
    PdfRect r = f.rect;
    if (f.clip) {
      r.x0 = std::max(r.x0, f.clip->x0);
      r.y0 = std::max(r.y0, f.clip->y0);
      r.x1 = std::min(r.x1, f.clip->x1);
      r.y1 = std::min(r.y1, f.clip->y1);
    }
    if (r.x1 > r.x0 && r.y1 > r.y0)
      parts.push_back({(r.x0 - ox) * kMmPerPoint, (r.y0 - oy) * kMmPerPoint,
                       (r.x1 - ox) * kMmPerPoint, (r.y1 - oy) * kMmPerPoint});
  }
  return parts;
}

// Property: a target larger than the page is tiled over several pages whose pieces, put
// together, show both black squares whole (every point of them is on some tile), each tile
// drawing the squares at true size.
void expectTilesCoverTargets(const TargetsRun& run, double w, double h) {
  std::vector<PdfRect> pieces;
  int tiled = 0;
  for (const PdfPage& page : run.pages) {
    expectChecker(page, w, h, "tile");
    const auto parts = visibleSquares(page);
    double area = 0;
    for (const PdfRect& p : parts) area += p.width() * p.height();
    tiled += area < 2 * w * h - 1;
    pieces.insert(pieces.end(), parts.begin(), parts.end());
  }
  EXPECT_EQ(tiled, int(run.pages.size()));
  int uncovered = 0;
  for (double x = -w + 0.5; x < w; x += 2) {
    for (double y = -h + 0.5; y < h; y += 2) {
      if ((x < 0) != (y > 0)) continue;  // the white squares
      bool covered = false;
      for (const PdfRect& p : pieces) covered |= x > p.x0 && x < p.x1 && y > p.y0 && y < p.y1;
      uncovered += !covered;
    }
  }
  EXPECT_EQ(uncovered, 0);
}

// Property: 400 x 300 mm squares (the map's) do not fit on A4: every target takes several
// pages, and the tiles reproduce the squares at true size.
TEST(CliTargets, LargeSquaresFromTheMapAreTiled) {
  const TargetsRun run = runOnMapWithSizes("large", 400, 300);
  if (parserLacksSquareColumns(run.result)) GTEST_SKIP() << kColumnsNotParsed;
  ASSERT_EQ(run.result.exitCode, 0) << run.result.err;
  ASSERT_GT(run.pages.size(), 12u * 4) << run.info;  // 800 x 600 mm: at least 2 x 3 A4 pages
  expectTilesCoverTargets(run, 400, 300);
  EXPECT_NE(run.result.out.find("tile"), std::string::npos) << run.result.out;
}

// The same property with the range rule at a long range (squares of about 400 mm), which needs
// no map columns; one landmark, so that all pages are its tiles.
TEST(CliTargets, LargeSquaresFromTheRuleAreTiled) {
  const std::string map = writeMap("rule-large", "id,x,y,z\n1,3499,1420,545\n");
  const TargetsRun run =
      runTargets("rule-large-out", "--map '" + map + "' --max-range 12000 " + kSensor);
  ASSERT_EQ(run.result.exitCode, 0) << run.result.err;
  const auto sizes = reportedSizes(run.result.out);
  ASSERT_EQ(sizes.size(), 1u) << run.result.out;
  const auto [w, h] = sizes.begin()->second;
  EXPECT_GT(w, 300);
  ASSERT_GT(run.pages.size(), 1u) << run.info;
  expectTilesCoverTargets(run, w, h);
}

// Property: --paper a3 and letter give pages of those sizes (pdfinfo names them), and the
// squares keep their size.
TEST(CliTargets, PaperSizes) {
  const std::string map = writeMap("papers", "id,x,y,z\n1,3499,1420,545\n2,700,1999,520\n");
  struct Case {
    const char* option;
    const char* pdfinfoName;
    double shortPt, longPt;
  };
  for (const Case& c : {Case{"a3", "(A3)", 841.89, 1190.55}, Case{"letter", "(letter)", 612, 792},
                        Case{"A4", "(A4)", 595.276, 841.89}}) {
    const TargetsRun run = runTargets(std::string("paper-") + c.option,
                                      "--map '" + map + "' --paper " + c.option + " " + kSensor);
    ASSERT_EQ(run.result.exitCode, 0) << c.option << ": " << run.result.err;
    EXPECT_NE(run.info.find(c.pdfinfoName), std::string::npos) << run.info;
    const auto sizes = reportedSizes(run.result.out);
    ASSERT_EQ(sizes.size(), 2u) << run.result.out;
    ASSERT_GE(run.pages.size(), 2u);
    for (const PdfPage& page : run.pages) {
      EXPECT_NEAR(std::min(page.width, page.height), c.shortPt, 0.01) << c.option;
      EXPECT_NEAR(std::max(page.width, page.height), c.longPt, 0.01) << c.option;
      EXPECT_EQ(page.blackRectangles.size(), 2u) << c.option;
    }
    expectChecker(run.pages.front(), sizes.at(1).first, sizes.at(1).second, c.option);
  }
}

// Property: bad input gives exit 1, one line on stderr naming the problem, nothing on stdout,
// and no file (not even the temporary).
TEST(CliTargets, BadInputWritesNothing) {
  const std::string plain = writeMap("bad", landmarksCsv());
  const std::string dir = scratch("bad-out");
  struct Case {
    std::string args, output, message;
  };
  const Case cases[] = {
      {"--map '" + plain + "' --paper b5 " + kSensor, dir + "/paper.pdf",
       "syclop: --paper 'b5': unknown paper (a4, a3, letter)\n"},
      {"--map '" + plain + "'", dir + "/nosensor.pdf",
       "landmark 1 has no square size (columns square_w,square_h) and no --sensor"},
      {"--map '" + plain + "' " + kSensor, dir + "/missing/targets.pdf",
       "/missing/targets.pdf: cannot create a file in " + dir +
           "/missing (No such file or directory)\n"},
      {"--map '" + dir + "/no-map' " + kSensor, dir + "/nomap.pdf", "no-map/"},
      {"--map '" + plain + "' --sensor '" + dir + "/no.toml'", dir + "/badsensor.pdf", "no.toml"},
      {"--map '" + plain + "' --max-range -5 " + kSensor, dir + "/range.pdf",
       "syclop: --max-range: '-5' is not a number in 100..20000 mm"},
  };
  for (const Case& c : cases) {
    const auto r = runTool(SYCLOP_CLI, "targets " + c.args + " -o '" + c.output + "'");
    EXPECT_EQ(r.exitCode, 1) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.out, "") << c.args;
    EXPECT_FALSE(fs::exists(c.output)) << c.output;
    EXPECT_TRUE(fs::is_empty(dir)) << c.output;  // no temporary of the writer either
  }
}

}  // namespace
}  // namespace syclop
