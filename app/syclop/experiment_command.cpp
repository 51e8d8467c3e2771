// `syclop experiment table4`: localizes the recorded Table 4 frames, prints the paper's table
// beside ours, writes table4.csv and a plot of the trajectory (truth, paper, ours), and ends with
// a JSON summary line.
#include "experiment_command.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "cli_common.hpp"
#include "locate_json.hpp"
#include "office_command.hpp"
#include "plot.hpp"
#include "robustness_command.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/formats/truth_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop::cli {

namespace {

struct ExperimentArgs {
  std::string sensor = "board/sensors/syclop-paper.toml";
  std::string map = "board/maps/paper-lab";
  std::string frames = "tests/data/frames/table4";
  std::string paper = "tests/data/paper/table4.csv";
  std::string base;  // empty: built in memory with the defaults of `syclop base build`
  std::string out = "out/table4";
};

struct PaperRow {
  double theoryX, theoryY, x, y, z, rx, ry, rz;
};

// The paper's table has 21 rows of 9 numbers: 64 KiB is far more than it needs.
constexpr std::size_t kMaxPaperTableBytes = std::size_t(1) << 16;

Result<std::vector<PaperRow>> loadPaperTable(const std::string& path) {
  auto text = readTextFile(path, "paper table", kMaxPaperTableBytes);
  if (!text) return text.error();
  std::istringstream in(*text);
  std::string line;
  std::getline(in, line);  // header
  std::vector<PaperRow> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    double v[9];
    std::string why;
    if (!parseNumberList(line, ',', v, &why))
      return Error{path + ":" + std::to_string(n) + ": " + why};
    rows.push_back({v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]});
  }
  return rows;
}

double wrapDeg(double d) {
  return wrapDegrees(d);
}

struct Row {
  int frame;
  Pose<double> truth;
  LocalizeResult ours;
  double ms;
  const PaperRow* paper;
};

// Trajectory plot in the style of the paper's Figure 14: x, y of truth, paper and ours, as
// `stem`.png and `stem`.svg.
Status plot(const std::vector<Row>& rows, const std::string& stem) {
  std::vector<Vec2<double>> truth;
  std::vector<Vec2<double>> paper;
  std::vector<Vec2<double>> ours;
  double worst = 0;
  for (const Row& r : rows) {
    truth.push_back(r.truth.t.head<2>());
    if (r.paper) paper.emplace_back(r.paper->x, r.paper->y);
    if (!r.ours.valid) continue;
    ours.push_back(r.ours.pose.t.head<2>());
    worst = std::max(worst, (r.ours.pose.t - r.truth.t).head<2>().norm());
  }
  Plot chart("Table 4 trajectory: truth, the paper's result, ours", "x (mm)", "y (mm)");
  chart.setEqualAspect(true);
  chart.addLine(truth, kPlotGreen, 2, "");
  chart.addPoints(truth, kPlotGreen, Marker::kDot, 5, "truth");
  chart.addPoints(paper, kPlotRed, Marker::kCross, 9, "paper (computed)");
  chart.addPoints(ours, kPlotBlue, Marker::kCircle, 10, "ours (valid poses)");
  char note[120];
  std::snprintf(note, sizeof note, "ours: %zu of %zu frames valid, worst planar error %.3f mm",
                ours.size(), rows.size(), worst);
  chart.setNote(note);
  return chart.write(stem, 1000, 640);
}

int runTable4(const ExperimentArgs& a) {
  auto truth = loadTruth(a.frames);
  if (!truth) return fail(truth.error());
  auto paper = loadPaperTable(a.paper);
  if (!paper) return fail(paper.error());
  auto setup = loadLocalizer(a.sensor, a.map, a.base);
  if (!setup) return fail(setup.error());
  Localizer& loc = *(*setup)->localizer;

  std::vector<Row> rows;
  for (const TruthPose& t : *truth) {
    auto img = readImage(t.image);
    if (!img) return fail(img.error());
    const auto t0 = std::chrono::steady_clock::now();
    const LocalizeResult r = loc.locate(img->view());  // absolute: no prior, as in the paper
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const PaperRow* p =
        t.frame >= 1 && t.frame <= int(paper->size()) ? &(*paper)[t.frame - 1] : nullptr;
    rows.push_back({t.frame, t.pose, r, ms, p});
  }

  mkdir(a.out.c_str(), 0755);  // an existing folder is fine; a failure shows when writing
  std::string csv =
      "n,theory_x_mm,theory_y_mm,truth_z_mm,truth_rz_deg,paper_x_mm,paper_y_mm,paper_rz_deg,"
      "paper_planar_err_mm,ours_valid,ours_x_mm,ours_y_mm,ours_z_mm,ours_rx_deg,ours_ry_deg,"
      "ours_rz_deg,ours_planar_err_mm,ours_rz_err_deg,ours_rms_px,ours_inliers,ours_ms\n";
  std::printf(
      "  N | theoretical       | paper (computed)            | ours                                "
      "                   | error ours        | error paper\n"
      "    |   Tx       Ty     |   Tx       Ty      Rz       |   Tx        Ty        Tz      Rx   "
      "   Ry      Rz      |  planar    Rz     |  planar    Rz\n"
      "    |  (mm)     (mm)    |  (mm)     (mm)    (deg)    |  (mm)      (mm)      (mm)   (deg)  "
      " (deg)   (deg)     |   (mm)    (deg)   |   (mm)    (deg)\n");
  double maxPlanar = 0;
  double sum2 = 0;
  double maxRz = 0;
  double paperMax = 0;
  double paperSum2 = 0;
  int valid = 0;
  for (const Row& r : rows) {
    const Pose<double>& o = r.ours.pose;
    const double planar = std::hypot(o.t.x() - r.truth.t.x(), o.t.y() - r.truth.t.y());
    const double rzErr = wrapDeg(radToDeg(o.r.z() - r.truth.r.z()));
    const double rzDeg = wrapDeg(radToDeg(o.r.z())) < 0 ? wrapDeg(radToDeg(o.r.z())) + 360
                                                        : wrapDeg(radToDeg(o.r.z()));
    double pPlanar = NAN;
    double pRz = NAN;
    if (r.paper) {
      pPlanar = std::hypot(r.paper->x - r.truth.t.x(), r.paper->y - r.truth.t.y());
      pRz = wrapDeg(r.paper->rz - radToDeg(r.truth.r.z()));
      paperMax = std::max(paperMax, pPlanar);
      paperSum2 += pPlanar * pPlanar;
    }
    if (r.ours.valid) {
      ++valid;
      maxPlanar = std::max(maxPlanar, planar);
      sum2 += planar * planar;
      maxRz = std::max(maxRz, std::abs(rzErr));
    }
    std::printf(
        "%3d | %8.2f %8.2f | %8.2f %8.2f %7.2f  | %s%8.2f  %8.2f  %7.2f  %6.3f  %6.3f  %7.3f   | "
        "%7.2f  %7.3f  | %7.2f  %6.2f\n",
        r.frame, r.truth.t.x(), r.truth.t.y(), r.paper ? r.paper->x : NAN,
        r.paper ? r.paper->y : NAN, r.paper ? r.paper->rz : NAN, r.ours.valid ? " " : "!", o.t.x(),
        o.t.y(), o.t.z(), radToDeg(o.r.x()), radToDeg(o.r.y()), rzDeg, planar, rzErr, pPlanar, pRz);
    char line[600];
    std::snprintf(
        line, sizeof line,
        "%d,%.2f,%.2f,%.3f,%.3f,%.2f,%.2f,%.2f,%.3f,%d,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.3f,"
        "%.4f,%.4f,%d,%.3f\n",
        r.frame, r.truth.t.x(), r.truth.t.y(), r.truth.t.z(), radToDeg(r.truth.r.z()),
        r.paper ? r.paper->x : NAN, r.paper ? r.paper->y : NAN, r.paper ? r.paper->rz : NAN,
        pPlanar, r.ours.valid ? 1 : 0, o.t.x(), o.t.y(), o.t.z(), radToDeg(o.r.x()),
        radToDeg(o.r.y()), rzDeg, planar, rzErr, r.ours.rmsPx, r.ours.inliers, r.ms);
    csv += line;
  }
  const Status written = writeFileAtomically(a.out + "/table4.csv", csv);
  if (!written) return fail(written.error());
  const Status plotted = plot(rows, a.out + "/table4");
  if (!plotted) return fail(plotted.error());
  const double n = std::max(1, valid);
  std::printf(
      "paper: max planar %.1f mm, RMS %.1f mm; ours: max planar %.2f mm, RMS %.2f mm, "
      "max rz %.3f deg, %d/%zu valid; wrote %s/table4.csv, table4.png and table4.svg\n",
      paperMax, std::sqrt(paperSum2 / double(rows.size())), maxPlanar, std::sqrt(sum2 / n), maxRz,
      valid, rows.size(), a.out.c_str());
  nlohmann::ordered_json summary;
  summary["max_planar_mm"] = jsonNumber(maxPlanar, 3);
  summary["rms_planar_mm"] = jsonNumber(std::sqrt(sum2 / n), 3);
  summary["max_rz_deg"] = jsonNumber(maxRz, 4);
  summary["valid"] = valid;
  std::printf("%s\n", summary.dump().c_str());
  return valid == int(rows.size()) ? 0 : kExitDataError;
}

}  // namespace

void addExperimentCommand(CLI::App& app, std::function<int()>* run) {
  CLI::App* exp = app.add_subcommand("experiment",
                                     "Run one of the paper's experiments, or the robustness sweep");
  exp->require_subcommand(1);
  auto a = std::make_shared<ExperimentArgs>();
  CLI::App* t4 = exp->add_subcommand(
      "table4", "The Table 4 trajectory: localize its 21 recorded frames, compare with the paper");
  t4->add_option("--out", a->out, "Folder for table4.csv, table4.png and table4.svg")
      ->capture_default_str();
  t4->add_option("--sensor", a->sensor, "Sensor file")->capture_default_str();
  t4->add_option("--map", a->map, "Map folder")->capture_default_str();
  t4->add_option("--frames", a->frames, "Recorded frames with truth.csv")->capture_default_str();
  t4->add_option("--paper", a->paper, "The paper's Table 4 (csv)")->capture_default_str();
  t4->add_option("--base", a->base, "Image base file (default: built in memory)");
  t4->callback([a, run] { *run = [a] { return runTable4(*a); }; });
  addRobustnessCommand(*exp, run);
  addOfficeCommand(*exp, run);
}

}  // namespace syclop::cli
