// `syclop base build` (multithreaded, with progress on a terminal) and `syclop locate`.
#include "localize_commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "cli_common.hpp"
#include "locate_json.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/formats/base_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop::cli {

namespace {

struct BaseArgs {
  std::string sensor, map, output, area;
  double grid = kDefaultGridMm;
  double orientStep = kDefaultOrientStepDeg;
  double height = kDefaultHeightMm;
  double cell = kDefaultCellMm;
  int threads = int(std::max(1u, std::thread::hardware_concurrency()));
};

constexpr NumberRange kGridRange{10, 10000, "mm"};
constexpr NumberRange kOrientStepRange{0.01, 360, "degrees"};
constexpr NumberRange kHeightRange{0, 10000, "mm"};
constexpr NumberRange kCellRange{10, 10000, "mm"};
constexpr NumberRange kAreaRange{-kMaxCoordinateMm, kMaxCoordinateMm, "mm"};

struct FloorArea {
  double xmin, xmax, ymin, ymax;
};

// --area "XMIN,XMAX,YMIN,YMAX", each within kAreaRange, min below max.
Result<FloorArea> parseArea(const std::string& text) {
  double v[4];
  std::string why;
  if (!parseNumberList(text, ',', v, &why))
    return Error{"--area '" + text + "': " + why + " (expected XMIN,XMAX,YMIN,YMAX in mm)"};
  constexpr const char* kNames[4] = {"XMIN", "XMAX", "YMIN", "YMAX"};
  for (int k = 0; k < 4; ++k)
    if (auto bad = checkNumber(v[k], "--area", kNames[k], kAreaRange)) return *bad;
  if (v[0] >= v[1] || v[2] >= v[3])
    return Error{"--area '" + text + "': empty area (XMIN must be below XMAX, YMIN below YMAX)"};
  return FloorArea{v[0], v[1], v[2], v[3]};
}

// The default area is the landmarks' extent: they must lie where --area could reach.
std::optional<Error> checkLandmarkArea(const std::vector<Landmark>& landmarks,
                                       const std::string& map) {
  if (landmarks.empty()) return Error{map + ": no landmarks, so no area (give --area)"};
  for (const Landmark& l : landmarks)
    for (const double v : {l.position.x(), l.position.y()})
      if (!(std::abs(v) <= kMaxCoordinateMm))
        return Error{map + ": landmark " + std::to_string(l.id) + " at " + formatNumber(v) +
                     " mm, beyond the " + rangeText(kAreaRange) + " a base covers"};
  return std::nullopt;
}

int runBaseBuild(const BaseArgs& a) {
  // The orientations must tile the full turn (the ranges are checked by the command line).
  const double orientations = 360.0 / a.orientStep;
  if (std::abs(orientations - std::round(orientations)) > 1e-6)
    return fail(Error{"--orient-step " + formatNumber(a.orientStep) +
                      ": must divide 360 degrees (e.g. 0.5, 1, 2)"});
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  // The landmarks first: a map over the limits is refused before its scene is read.
  auto landmarks = loadMapLandmarks(a.map);
  if (!landmarks) return fail(landmarks.error());
  BaseGrid grid;
  if (a.area.empty()) {
    if (auto bad = checkLandmarkArea(*landmarks, a.map)) return fail(*bad);
    grid = gridForLandmarks(*landmarks, a.grid, a.orientStep, a.height);
  } else {
    auto area = parseArea(a.area);
    if (!area) return fail(area.error());
    grid = gridForArea(area->xmin, area->xmax, area->ymin, area->ymax, a.grid, a.height,
                       int(std::lround(orientations)));
  }
  const BaseGrid cells = cellsForGrid(grid, a.cell);
  // Within the ranges of --area, --grid and --cell the grids' counts cannot overflow (at most
  // 200000 windows a side).
  if (auto tooLarge =
          checkBaseSize(grid, cells, a.area.empty() ? a.map + " (its landmarks' extent)" : "--area",
                        "use a larger --grid or --cell, or a smaller --area"))
    return fail(*tooLarge);
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  const SensorModel<double> model(*sensor);
  const Bvh bvh(map->scene);
  const ImageBase base =
      buildBaseParallel(model, map->landmarks, sceneSight(model, bvh), grid, cells, a.threads,
                        isatty(STDERR_FILENO), floorTest(bvh, grid.z));
  const Status written =
      writeBaseFile(a.output, sensorDigest(*sensor), landmarkDigest(map->landmarks), base.view());
  if (!written) return fail(written.error());
  int fewest = kEntryPoints;
  for (const BaseSlots16& s : base.slots) fewest = std::min(fewest, s.count());
  std::printf(
      "%s: %d x %d positions (%.0f mm, from %.1f, %.1f), %d orientations searched, %d x %d "
      "visibility cells (%.0f mm), %zu landmarks, sensor height %.1f mm, %.2f MB\n",
      a.output.c_str(), grid.nx, grid.ny, grid.step, grid.x0, grid.y0, grid.orientations, cells.nx,
      cells.ny, cells.step, map->landmarks.size(), grid.z, baseBytes(grid, cells) / 1e6);
  return 0;
}

struct LocateArgs {
  std::string sensor, map, base;
  std::vector<std::string> frames;
  bool track = false;
};

int runLocate(const LocateArgs& a) {
  auto setup = loadLocalizer(a.sensor, a.map, a.base);
  if (!setup) return fail(setup.error());
  Localizer& loc = *(*setup)->localizer;
  bool havePrior = false;
  Pose<double> prior;
  int failures = 0;
  for (const std::string& f : a.frames) {
    auto img = readImage(f);
    if (!img) {
      std::fprintf(stderr, "syclop: %s\n", img.error().message.c_str());
      ++failures;
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const LocalizeResult r = loc.locate(img->view(), a.track && havePrior ? &prior : nullptr);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    havePrior = r.valid;
    prior = r.pose;
    std::printf("%s\n", locateJson(f, r, ms).c_str());
  }
  return failures > 0 ? kExitDataError : 0;
}

}  // namespace

void addLocalizeCommands(CLI::App& app, std::function<int()>* run) {
  CLI::App* base = app.add_subcommand("base", "The image base of landmark projections");
  base->require_subcommand(1);
  auto b = std::make_shared<BaseArgs>();
  CLI::App* build = base->add_subcommand(
      "build",
      "Build the image base for a sensor and a map (exact model, the map's walls hiding "
      "landmarks), to flash to the robot");
  build->add_option("--sensor", b->sensor, "Sensor file (TOML)")->required();
  build->add_option("--map", b->map, "Map folder (its landmarks are used)")->required();
  build->add_option("-o,--output", b->output, "Base file to write")->required();
  addNumberOption(build, "--grid", b->grid, "Window size of the position grid", kGridRange)
      ->capture_default_str();
  addNumberOption(build, "--orient-step", b->orientStep, "Orientation step (divides 360)",
                  kOrientStepRange)
      ->capture_default_str();
  addNumberOption(build, "--height", b->height, "Sensor (mirror apex) height above the floor",
                  kHeightRange)
      ->capture_default_str();
  addNumberOption(build, "--cell", b->cell,
                  "Visibility cell: what each position of the floor sees is stored this finely",
                  kCellRange)
      ->capture_default_str();
  build->add_option("--area", b->area,
                    "Floor area XMIN,XMAX,YMIN,YMAX in mm, each " + rangeText(kAreaRange) +
                        " (default: the landmarks' extent); the base may have at most 1 GB");
  addNumberOption(build, "--threads", b->threads, "Worker threads", kThreadsRange)
      ->capture_default_str();
  build->callback([b, run] { *run = [b] { return runBaseBuild(*b); }; });

  auto l = std::make_shared<LocateArgs>();
  CLI::App* locate =
      app.add_subcommand("locate", "Localize frames: one JSON line per frame (mm, degrees)");
  locate->add_option("--sensor", l->sensor, "Sensor file (TOML)")->required();
  locate->add_option("--map", l->map, "Map folder (its landmarks)")->required();
  locate->add_option("--base", l->base, "Image base file (syclop base build)")->required();
  locate->add_option("frames", l->frames, "Frames (PGM or PNG)")->required();
  locate->add_flag("--track", l->track,
                   "Treat the frames as a sequence: start each from the last valid pose");
  locate->callback([l, run] { *run = [l] { return runLocate(*l); }; });
}

}  // namespace syclop::cli
