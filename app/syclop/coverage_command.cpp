#include "coverage_command.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "plot.hpp"
#include "syclop/algo/matching/image_base.hpp"
#include "syclop/algo/simulator/bvh.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/algo/solving/pose_solver.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop::cli {

namespace {

// The most positions one run may have (a 100 x 100 m floor at 100 mm).
constexpr double kMaxPositions = 1e6;

struct CoverageArgs {
  std::string sensor, map, output, csv;
  double stepMm = 200;
  double heightMm = kDefaultHeightMm;
  double pixelSigma = 0.05;
  double weakMm = 1.0;
  double clearanceMm = 250;
};

enum class Place : std::uint8_t { kNotFloor, kGood, kWeak, kImpossible };

const char* placeName(Place p) {
  switch (p) {
    case Place::kNotFloor:
      return "not-floor";
    case Place::kGood:
      return "good";
    case Place::kWeak:
      return "weak";
    case Place::kImpossible:
      return "impossible";
  }
  return "?";
}

struct Cell {
  Vec2<double> at;
  Place place = Place::kNotFloor;
  int visible = 0;
  double sigmaPlanarMm = NAN;  // sqrt of the largest eigenvalue of the x, y covariance
  double sigmaRzDeg = NAN;
  const char* why = "";  // impossible: the reason
};

// What the solver's covariance predicts at `pose` from the visible landmarks' exact images,
// each coordinate with `pixelSigma` of noise; the nearest kMaxCorrespondences at most.
void predict(const PoseSolver& solver, const Pose<double>& pose,
             std::vector<std::pair<double, Correspondence>>& seen, Cell* cell) {
  std::sort(seen.begin(), seen.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Correspondence> matches;
  for (std::size_t i = 0; i < seen.size() && i < std::size_t(kMaxCorrespondences); ++i)
    matches.push_back(seen[i].second);
  const int needed = solver.options().minInliers;
  if (int(matches.size()) < needed) {
    cell->place = Place::kImpossible;
    cell->why = "too few landmarks";
    return;
  }
  const PoseSolution s = solver.solve(matches, pose);
  if (!s.valid) {
    cell->place = Place::kImpossible;
    cell->why = poseRejectionName(s.rejection);
    return;
  }
  const Eigen::SelfAdjointEigenSolver<Mat<double, 2, 2>> eig(
      s.covariance.topLeftCorner<2, 2>().eval());
  cell->sigmaPlanarMm = std::sqrt(std::max(eig.eigenvalues()[1], 0.0));
  cell->sigmaRzDeg = radToDeg(std::sqrt(std::max(s.covariance(5, 5), 0.0)));
}

// Connected areas (4-neighbours) of the cells in `place`, as "x A..B mm, y C..D mm: N positions,
// at most K landmarks visible" lines, largest first.
std::vector<std::string> areas(const std::vector<Cell>& cells, int nx, int ny, Place place,
                               double stepMm) {
  std::vector<int> label(cells.size(), -1);
  struct Area {
    double x0, x1, y0, y1;
    int count, maxVisible;
    double maxSigma;
  };
  std::vector<Area> found;
  for (int start = 0; start < int(cells.size()); ++start) {
    if (cells[std::size_t(start)].place != place || label[std::size_t(start)] >= 0) continue;
    Area a{1e300, -1e300, 1e300, -1e300, 0, 0, 0};
    std::vector<int> stack{start};
    label[std::size_t(start)] = int(found.size());
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      const Cell& cell = cells[std::size_t(c)];
      a.x0 = std::min(a.x0, cell.at.x());
      a.x1 = std::max(a.x1, cell.at.x());
      a.y0 = std::min(a.y0, cell.at.y());
      a.y1 = std::max(a.y1, cell.at.y());
      ++a.count;
      a.maxVisible = std::max(a.maxVisible, cell.visible);
      if (std::isfinite(cell.sigmaPlanarMm)) a.maxSigma = std::max(a.maxSigma, cell.sigmaPlanarMm);
      const int i = c / ny;
      const int j = c % ny;
      const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
      for (const auto& n : next) {
        if (n[0] < 0 || n[0] >= nx || n[1] < 0 || n[1] >= ny) continue;
        const int k = n[0] * ny + n[1];
        if (cells[std::size_t(k)].place != place || label[std::size_t(k)] >= 0) continue;
        label[std::size_t(k)] = int(found.size());
        stack.push_back(k);
      }
    }
    found.push_back(a);
  }
  std::sort(found.begin(), found.end(),
            [](const Area& a, const Area& b) { return a.count > b.count; });
  std::vector<std::string> out;
  for (const Area& a : found) {
    char line[200];
    const double h = stepMm / 2;
    std::snprintf(line, sizeof line,
                  "x %.0f..%.0f mm, y %.0f..%.0f mm: %d positions, at most %d landmarks visible",
                  a.x0 - h, a.x1 + h, a.y0 - h, a.y1 + h, a.count, a.maxVisible);
    std::string s = line;
    if (place == Place::kWeak) {
      std::snprintf(line, sizeof line, ", sigma up to %.2f mm", a.maxSigma);
      s += line;
    }
    out.push_back(s);
  }
  return out;
}

// One colour class of a heat map: the cells whose value is in (lo, hi].
struct HeatClass {
  double lo, hi;
  Colour colour;
  std::string label;
};

// A heat map of the floor: each floor cell coloured by the class of value(cell) (NaN: the last
// class, for the impossible places), with the walls at the sensor's height and the landmarks.
Status plotFloor(const std::string& stem, const std::string& title, const Map& map,
                 const CoverageArgs& a, const std::vector<Cell>& cells,
                 const std::vector<HeatClass>& classes, double (*value)(const Cell&),
                 const std::string& note) {
  Plot plot(title, "x (mm)", "y (mm)");
  plot.setEqualAspect(true);
  for (const HeatClass& c : classes) {
    std::vector<Vec2<double>> centres;
    for (const Cell& cell : cells) {
      if (cell.place == Place::kNotFloor) continue;
      const double v = value(cell);
      const bool last = &c == &classes.back();
      if ((std::isnan(v) && last) || (v > c.lo && v <= c.hi)) centres.push_back(cell.at);
    }
    plot.addCells(centres, a.stepMm, c.colour, c.label);
  }
  // The walls near the grid (not the box a floor plan's scene is closed with).
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Landmark& l : map.landmarks) {
    x0 = std::min(x0, l.position.x() - 500);
    x1 = std::max(x1, l.position.x() + 500);
    y0 = std::min(y0, l.position.y() - 500);
    y1 = std::max(y1, l.position.y() + 500);
  }
  std::vector<std::pair<Vec2<double>, Vec2<double>>> walls;
  for (const auto& w : sliceScene(map.scene, a.heightMm)) {
    const auto near = [&](const Vec2<double>& p) {
      return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
    };
    if (near(w.first) && near(w.second)) walls.push_back(w);
  }
  plot.addSegments(walls, kPlotBlack, 1.5, "walls at sensor height");
  std::vector<Vec2<double>> landmarks;
  for (const Landmark& l : map.landmarks) landmarks.push_back(l.position.head<2>());
  plot.addPoints(landmarks, kPlotBlue, Marker::kSquare, 6, "landmark");
  plot.setNote(note);
  return plot.write(stem, 1100, 800);
}

constexpr Colour kBest{0.2, 0.62, 0.3};
constexpr Colour kGood{0.55, 0.8, 0.45};
constexpr Colour kFair{0.92, 0.85, 0.35};
constexpr Colour kWeak{0.97, 0.6, 0.25};
constexpr Colour kImpossible{0.85, 0.2, 0.2};

// STEM.png/.svg: the predicted planar sigma; STEM-visible.png/.svg: the landmarks visible.
Status plotCoverage(const std::string& stem, const Map& map, const CoverageArgs& a,
                    const std::vector<Cell>& cells, int minInliers) {
  char label[4][64];
  std::snprintf(label[0], sizeof label[0], "sigma up to %.2g mm", a.weakMm / 10);
  std::snprintf(label[1], sizeof label[1], "%.2g .. %.2g mm", a.weakMm / 10, a.weakMm / 3);
  std::snprintf(label[2], sizeof label[2], "%.2g .. %.2g mm", a.weakMm / 3, a.weakMm);
  std::snprintf(label[3], sizeof label[3], "above %.2g mm (weak)", a.weakMm);
  const std::vector<HeatClass> sigma = {
      {-1, a.weakMm / 10, kBest, label[0]},
      {a.weakMm / 10, a.weakMm / 3, kGood, label[1]},
      {a.weakMm / 3, a.weakMm, kFair, label[2]},
      {a.weakMm, INFINITY, kWeak, label[3]},
      {INFINITY, INFINITY, kImpossible, "impossible"},
  };
  char note[200];
  std::snprintf(note, sizeof note,
                "largest planar sigma of the pose solver's covariance for %.2g px of noise per "
                "coordinate; %.0f mm grid, %.0f mm clearance",
                a.pixelSigma, a.stepMm, a.clearanceMm);
  Status s = plotFloor(
      stem, "Coverage of " + a.map + ": predicted planar sigma", map, a, cells, sigma,
      [](const Cell& c) { return c.sigmaPlanarMm; }, note);
  if (!s) return s;
  char few[64];
  std::snprintf(few, sizeof few, "fewer than %d (impossible)", minInliers);
  char some[64];
  std::snprintf(some, sizeof some, "%d .. 7", minInliers);
  const std::vector<HeatClass> visible = {
      {15.5, INFINITY, kBest, "16 or more"},
      {11.5, 15.5, kGood, "12 .. 15"},
      {7.5, 11.5, kFair, "8 .. 11"},
      {minInliers - 0.5, 7.5, kWeak, some},
      {-1, minInliers - 0.5, kImpossible, few},
  };
  std::snprintf(note, sizeof note,
                "landmarks in the mirror, their squares at least 6 px, not hidden by the scene; "
                "%.0f mm grid",
                a.stepMm);
  return plotFloor(
      stem + "-visible", "Coverage of " + a.map + ": landmarks visible", map, a, cells, visible,
      [](const Cell& c) { return double(c.visible); }, note);
}

int runCoverage(const CoverageArgs& a) {
  if (a.output.size() < 5 || a.output.substr(a.output.size() - 4) != ".png")
    return fail(
        Error{"-o " + a.output + ": must name a .png file (the .svg is written beside it)"});
  auto params = loadSensorFile(a.sensor);
  if (!params) return fail(params.error());
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  // The grid of the image base: the landmarks' extent, cells centred on it.
  double x0 = INFINITY;
  double x1 = -INFINITY;
  double y0 = INFINITY;
  double y1 = -INFINITY;
  for (const Landmark& l : map->landmarks) {
    x0 = std::min(x0, l.position.x());
    x1 = std::max(x1, l.position.x());
    y0 = std::min(y0, l.position.y());
    y1 = std::max(y1, l.position.y());
  }
  const int nx = std::max(1, int(std::floor((x1 - x0) / a.stepMm)));
  const int ny = std::max(1, int(std::floor((y1 - y0) / a.stepMm)));
  if (double(nx) * double(ny) > kMaxPositions) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "%s: %d x %d positions at --step %.0f mm, at most %.0f: take a larger step",
                  a.map.c_str(), nx, ny, a.stepMm, kMaxPositions);
    return fail(Error{msg});
  }
  const double ox = (x0 + x1) / 2 - (nx - 1) * a.stepMm / 2;
  const double oy = (y0 + y1) / 2 - (ny - 1) * a.stepMm / 2;

  const SensorModel<double> sensor(*params);
  const Bvh bvh(map->scene);
  PoseSolverOptions options;
  options.covarianceSigmaPx = a.pixelSigma;
  const PoseSolver solver(sensor, options);
  std::vector<Cell> cells(std::size_t(nx) * std::size_t(ny));
  std::vector<std::pair<double, Correspondence>> seen;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      Cell& cell = cells[std::size_t(i) * std::size_t(ny) + std::size_t(j)];
      cell.at = Vec2<double>(ox + i * a.stepMm, oy + j * a.stepMm);
      if (!isFreeFloor(bvh, cell.at, a.heightMm, a.clearanceMm)) continue;
      Pose<double> pose;
      pose.t = Vec3<double>(cell.at.x(), cell.at.y(), a.heightMm);
      seen.clear();
      for (const Landmark& l : map->landmarks) {
        Vec2<double> px;
        if (landmarkSight(sensor, bvh, pose, l, {}, &px) != Sight::kVisible) continue;
        seen.push_back({(l.position - pose.t).norm(), Correspondence{px, l.position}});
      }
      cell.visible = int(seen.size());
      cell.place = Place::kGood;
      predict(solver, pose, seen, &cell);
      if (cell.place == Place::kGood && cell.sigmaPlanarMm > a.weakMm) cell.place = Place::kWeak;
    }

  // Figures over the floor.
  std::vector<int> visible;
  std::vector<double> sigmas;
  int impossible = 0;
  int weak = 0;
  for (const Cell& c : cells) {
    if (c.place == Place::kNotFloor) continue;
    visible.push_back(c.visible);
    if (c.place == Place::kImpossible) ++impossible;
    if (c.place == Place::kWeak) ++weak;
    if (std::isfinite(c.sigmaPlanarMm)) sigmas.push_back(c.sigmaPlanarMm);
  }
  if (visible.empty())
    return fail(Error{a.map + ": no position of the grid is free floor (--clearance " +
                      std::to_string(int(a.clearanceMm)) + " mm)"});
  std::sort(visible.begin(), visible.end());
  std::sort(sigmas.begin(), sigmas.end());

  const std::string stem = a.output.substr(0, a.output.size() - 4);
  if (const Status s = plotCoverage(stem, *map, a, cells, options.minInliers); !s)
    return fail(s.error());
  if (!a.csv.empty()) {
    std::string csv = "x_mm,y_mm,place,visible,sigma_planar_mm,sigma_rz_deg,why\n";
    char line[200];
    for (const Cell& c : cells) {
      std::snprintf(line, sizeof line, "%.1f,%.1f,%s,%d,%.4f,%.5f,%s\n", c.at.x(), c.at.y(),
                    placeName(c.place), c.visible, c.sigmaPlanarMm, c.sigmaRzDeg, c.why);
      csv += line;
    }
    if (const Status s = writeFileAtomically(a.csv, csv); !s) return fail(s.error());
  }

  std::printf("coverage of %s: %zu positions of %d x %d at %.0f mm are free floor\n", a.map.c_str(),
              visible.size(), nx, ny, a.stepMm);
  std::printf("landmarks visible: min %d, median %d, max %d\n", visible.front(),
              visible[visible.size() / 2], visible.back());
  if (!sigmas.empty())
    std::printf("predicted planar sigma (%.2g px per coordinate): median %.3f mm, max %.3f mm\n",
                a.pixelSigma, sigmas[sigmas.size() / 2], sigmas.back());
  std::printf(
      "impossible (fewer than %d landmarks, or their geometry fixes no pose): %d "
      "positions\n",
      options.minInliers, impossible);
  for (const std::string& s : areas(cells, nx, ny, Place::kImpossible, a.stepMm))
    std::printf("  %s\n", s.c_str());
  std::printf("weak (planar sigma above %.2g mm): %d positions\n", a.weakMm, weak);
  for (const std::string& s : areas(cells, nx, ny, Place::kWeak, a.stepMm))
    std::printf("  %s\n", s.c_str());
  nlohmann::json summary;
  summary["positions"] = nx * ny;
  summary["floor"] = visible.size();
  summary["min_visible"] = visible.front();
  summary["median_visible"] = visible[visible.size() / 2];
  summary["impossible"] = impossible;
  summary["weak"] = weak;
  summary["median_sigma_planar_mm"] = sigmas.empty() ? NAN : sigmas[sigmas.size() / 2];
  summary["max_sigma_planar_mm"] = sigmas.empty() ? NAN : sigmas.back();
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

}  // namespace

void addCoverageCommand(CLI::App& map, std::function<int()>* run) {
  auto a = std::make_shared<CoverageArgs>();
  CLI::App* cmd = map.add_subcommand(
      "coverage",
      "How well each position of the floor can be localized: landmarks visible (in the "
      "mirror, large enough, not hidden) and the predicted planar sigma, as a heat map");
  cmd->add_option("--sensor", a->sensor, "Sensor file (TOML)")->required();
  cmd->add_option("--map", a->map, "Map folder")->required();
  cmd->add_option("-o,--output", a->output,
                  "Heat map of the predicted sigma, FILE.png (with FILE.svg, and "
                  "FILE-visible.png/.svg for the landmarks visible)")
      ->required();
  cmd->add_option("--csv", a->csv, "Also write every position as CSV");
  addNumberOption(cmd, "--step", a->stepMm, "Grid step", NumberRange{20, 5000, "mm"})
      ->capture_default_str();
  addNumberOption(cmd, "--height", a->heightMm, "Sensor (mirror apex) height above the floor",
                  NumberRange{1, 10000, "mm"})
      ->capture_default_str();
  addNumberOption(cmd, "--pixel-sigma", a->pixelSigma,
                  "Noise of an extracted point, per coordinate", NumberRange{0.001, 10, "px"})
      ->capture_default_str();
  addNumberOption(cmd, "--weak", a->weakMm, "Planar sigma above which a place is weak",
                  NumberRange{0.001, 1000, "mm"})
      ->capture_default_str();
  addNumberOption(cmd, "--clearance", a->clearanceMm,
                  "Free space the robot needs around the sensor", NumberRange{0, 5000, "mm"})
      ->capture_default_str();
  cmd->callback([a, run] { *run = [a] { return runCoverage(*a); }; });
}

}  // namespace syclop::cli
