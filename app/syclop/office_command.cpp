// `syclop experiment office`: drive/ localized in order, each frame from the last trusted pose
// (tracking, with the global search when that fails); then the drive's first frame from its last
// pose, rooms away (a kidnap: the global search must take over on that frame); then random/,
// every frame global. Writes office.csv and a plot of the floor with truth and results, and ends
// with one JSON line.
#include "office_command.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "locate_json.hpp"
#include "plot.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/truth_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop::cli {

namespace {

struct OfficeArgs {
  std::string sensor = "board/sensors/syclop-paper.toml";
  std::string map = "board/maps/office-floor";
  std::string frames = "tests/data/frames/office";
  std::string base;  // empty: built in memory with the defaults of `syclop base build`
  std::string out = "out/office";
};

// A result more than this far from the truth while valid is a confident wrong pose.
constexpr double kWrongMm = 50;
constexpr double kWrongDeg = 1;

struct Row {
  std::string set;
  int frame;
  Pose<double> truth;
  LocalizeResult r;
  double ms;
  double planarMm() const { return (r.pose.t - truth.t).head<2>().norm(); }
  double rzDeg() const { return std::abs(wrapDegrees(radToDeg(r.pose.r.z() - truth.r.z()))); }
  bool wrong() const { return r.valid && (planarMm() > kWrongMm || rzDeg() > kWrongDeg); }
};

Status plotOffice(const std::vector<Row>& rows, const Map& map, double heightMm,
                  const std::string& stem) {
  Plot plot("Office floor: the drive and the random poses, truth and ours", "x (mm)", "y (mm)");
  plot.setEqualAspect(true);
  plot.addSegments(sliceScene(map.scene, heightMm), kPlotBlack, 1.5, "walls at sensor height");
  std::vector<Vec2<double>> landmarks;
  for (const Landmark& l : map.landmarks) landmarks.push_back(l.position.head<2>());
  plot.addPoints(landmarks, kPlotGrey, Marker::kSquare, 4, "landmark");
  std::vector<Vec2<double>> drive, randomTruth, ours, failed;
  for (const Row& row : rows) {
    if (row.set == "drive") drive.push_back(row.truth.t.head<2>());
    if (row.set == "random") randomTruth.push_back(row.truth.t.head<2>());
    (row.r.valid ? ours : failed)
        .push_back(row.r.valid ? row.r.pose.t.head<2>() : row.truth.t.head<2>());
  }
  plot.addLine(drive, kPlotGreen, 2, "drive (truth)");
  plot.addPoints(randomTruth, kPlotGreen, Marker::kDot, 6, "random poses (truth)");
  plot.addPoints(ours, kPlotBlue, Marker::kCircle, 9, "ours (valid)");
  plot.addPoints(failed, kPlotRed, Marker::kCross, 11, "no pose (at the truth)");
  int valid = 0;
  for (const Row& row : rows) valid += row.r.valid;
  char note[160];
  std::snprintf(note, sizeof note,
                "%d of %zu frames valid; a valid pose is drawn where it was found", valid,
                rows.size());
  plot.setNote(note);
  return plot.write(stem, 1200, 860);
}

Result<std::vector<TruthPose>> loadSet(const OfficeArgs& a, const char* set) {
  return loadTruth(a.frames + "/" + set);
}

int runOffice(const OfficeArgs& a) {
  auto drive = loadSet(a, "drive");
  if (!drive) return fail(drive.error());
  auto random = loadSet(a, "random");
  if (!random) return fail(random.error());
  struct stat st {};
  if (stat(a.map.c_str(), &st) != 0)
    return fail(Error{a.map + ": no such map folder (the office floor is generated: python3 "
                              "board/maps/generate.py board/maps office-floor)"});
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  auto setup = loadLocalizer(a.sensor, a.map, a.base);
  if (!setup) return fail(setup.error());
  Localizer& loc = *(*setup)->localizer;

  std::vector<Row> rows;
  const auto locate = [&](const std::string& set, const TruthPose& t,
                          const Pose<double>* prior) -> Result<Row> {
    auto img = readImage(t.image);
    if (!img) return img.error();
    const auto t0 = std::chrono::steady_clock::now();
    const LocalizeResult r = loc.locate(img->view(), prior);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return Row{set, t.frame, t.pose, r, ms};
  };
  bool havePrior = false;
  Pose<double> prior;
  for (const TruthPose& t : *drive) {
    auto row = locate("drive", t, havePrior ? &prior : nullptr);
    if (!row) return fail(row.error());
    if (row->r.valid) prior = row->r.pose, havePrior = true;
    rows.push_back(*row);
  }
  // The kidnap: carried from the drive's end back to its start.
  if (!drive->empty()) {
    auto row = locate("kidnap", drive->front(), havePrior ? &prior : nullptr);
    if (!row) return fail(row.error());
    rows.push_back(*row);
  }
  for (const TruthPose& t : *random) {
    auto row = locate("random", t, nullptr);
    if (!row) return fail(row.error());
    rows.push_back(*row);
  }

  mkdir(a.out.c_str(), 0755);  // an existing folder is fine; a failure shows when writing
  std::string csv =
      "set,frame,truth_x_mm,truth_y_mm,truth_rz_deg,valid,tracked,status,x_mm,y_mm,z_mm,rx_deg,"
      "ry_deg,rz_deg,planar_err_mm,rz_err_deg,inliers,ms\n";
  int valid = 0, wrong = 0, tracked = 0;
  double maxPlanar = 0, maxRz = 0, sum2 = 0;
  std::vector<double> ms;
  for (const Row& row : rows) {
    const Pose<double>& o = row.r.pose;
    char line[400];
    std::snprintf(line, sizeof line,
                  "%s,%d,%.2f,%.2f,%.3f,%d,%d,%s,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.3f,%.4f,%d,%.3f\n",
                  row.set.c_str(), row.frame, row.truth.t.x(), row.truth.t.y(),
                  radToDeg(row.truth.r.z()), row.r.valid ? 1 : 0, row.r.tracked ? 1 : 0,
                  localizeStatusName(row.r.status), o.t.x(), o.t.y(), o.t.z(), radToDeg(o.r.x()),
                  radToDeg(o.r.y()), radToDeg(o.r.z()), row.planarMm(), row.rzDeg(), row.r.inliers,
                  row.ms);
    csv += line;
    ms.push_back(row.ms);
    tracked += row.r.tracked;
    if (!row.r.valid) continue;
    ++valid;
    wrong += row.wrong();
    maxPlanar = std::max(maxPlanar, row.planarMm());
    maxRz = std::max(maxRz, row.rzDeg());
    sum2 += row.planarMm() * row.planarMm();
  }
  const Status written = writeFileAtomically(a.out + "/office.csv", csv);
  if (!written) return fail(written.error());
  const Status plotted = plotOffice(rows, *map, kDefaultHeightMm, a.out + "/office");
  if (!plotted) return fail(plotted.error());
  std::sort(ms.begin(), ms.end());
  const double p99 = ms.empty() ? 0 : ms[std::min(ms.size() - 1, std::size_t(0.99 * ms.size()))];
  const Row* kidnap = nullptr;
  for (const Row& row : rows)
    if (row.set == "kidnap") kidnap = &row;
  int driveValid = 0, driveTracked = 0, randomValid = 0;
  for (const Row& row : rows) {
    if (row.set == "drive") driveValid += row.r.valid, driveTracked += row.r.tracked;
    if (row.set == "random") randomValid += row.r.valid;
  }
  std::printf(
      "drive: %d/%zu valid, %d tracked; kidnap: %s; random: %d/%zu valid; worst planar %.3f mm, "
      "worst rz %.4f deg, %d confident wrong; wrote %s/office.csv, office.png and office.svg\n",
      driveValid, drive->size(), driveTracked,
      kidnap == nullptr                                           ? "none"
      : kidnap->r.valid && !kidnap->r.tracked && !kidnap->wrong() ? "relocalized globally"
                                                                  : "not relocalized",
      randomValid, random->size(), maxPlanar, maxRz, wrong, a.out.c_str());
  nlohmann::ordered_json summary;
  summary["frames"] = int(rows.size());
  summary["valid"] = valid;
  summary["max_planar_mm"] = jsonNumber(maxPlanar, 3);
  summary["rms_planar_mm"] = jsonNumber(std::sqrt(sum2 / std::max(1, valid)), 3);
  summary["max_rz_deg"] = jsonNumber(maxRz, 4);
  summary["p99_ms"] = jsonNumber(p99, 2);
  summary["wrong"] = wrong;
  summary["drive_valid"] = driveValid;
  summary["drive_tracked"] = driveTracked;
  summary["kidnap_relocalized"] =
      kidnap != nullptr && kidnap->r.valid && !kidnap->r.tracked && !kidnap->wrong();
  summary["random_valid"] = randomValid;
  std::printf("%s\n", summary.dump().c_str());
  return valid == int(rows.size()) && wrong == 0 ? 0 : kExitDataError;
}

}  // namespace

void addOfficeCommand(CLI::App& experiment, std::function<int()>* run) {
  auto a = std::make_shared<OfficeArgs>();
  CLI::App* cmd = experiment.add_subcommand(
      "office",
      "The office floor: a drive through its doorways (tracked), a kidnap, random poses in "
      "every room");
  cmd->add_option("--out", a->out, "Folder for office.csv, office.png and office.svg")
      ->capture_default_str();
  cmd->add_option("--sensor", a->sensor, "Sensor file")->capture_default_str();
  cmd->add_option("--map", a->map, "Map folder (made by board/maps/generate.py)")
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "Folder with drive/ and random/, each with truth.csv")
      ->capture_default_str();
  cmd->add_option("--base", a->base, "Image base file (default: built in memory)");
  cmd->callback([a, run] { *run = [a] { return runOffice(*a); }; });
}

}  // namespace syclop::cli
