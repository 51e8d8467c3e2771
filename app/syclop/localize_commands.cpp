// `syclop base build` (multithreaded, with progress on a terminal) and `syclop locate`.
#include "localize_commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "cli_common.hpp"
#include "locate_json.hpp"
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
  double grid = kDefaultGridMm, orientStep = kDefaultOrientStepDeg, height = kDefaultHeightMm;
  int threads = int(std::max(1u, std::thread::hardware_concurrency()));
};

int runBaseBuild(const BaseArgs& a) {
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  auto landmarks = loadLocalizerLandmarks(a.map);
  if (!landmarks) return fail(landmarks.error());
  if (!(a.grid >= 10 && a.grid <= 10000))
    return fail(Error{"--grid " + std::to_string(a.grid) + ": must be 10..10000 mm"});
  const double nOrient = 360.0 / a.orientStep;
  if (!(a.orientStep > 0) || std::abs(nOrient - std::round(nOrient)) > 1e-6 || nOrient > 36000)
    return fail(Error{"--orient-step " + std::to_string(a.orientStep) +
                      ": must divide 360 degrees (e.g. 0.5, 1, 2)"});
  // The floor area: the landmarks' extent unless given.
  BaseGrid grid = gridForLandmarks(*landmarks, a.grid, a.orientStep, a.height);
  if (!a.area.empty()) {
    double area[4];
    std::string why;
    if (!parseNumberList(a.area, ',', area, &why) || area[0] >= area[1] || area[2] >= area[3])
      return fail(Error{"--area '" + a.area + "': " + (why.empty() ? "empty area" : why) +
                        " (expected XMIN,XMAX,YMIN,YMAX in mm)"});
    grid = gridForArea(area[0], area[1], area[2], area[3], a.grid, a.height, grid.orientations);
  }
  const std::vector<BaseEntry16> entries = buildBaseParallel(
      SensorModel<double>(*sensor), *landmarks, grid, a.threads, isatty(STDERR_FILENO));

  BaseFileInfo info;
  info.grid = grid;
  info.landmarkCount = int(landmarks->size());
  info.sensorDigest = sensorDigest(*sensor);
  info.landmarkDigest = landmarkDigest(*landmarks);
  const Status written = writeBaseFile(a.output, info, entries);
  if (!written) return fail(written.error());
  std::printf(
      "%s: %d x %d positions (%.0f mm, from %.1f, %.1f), %d orientations, %zu entries, "
      "sensor height %.1f mm\n",
      a.output.c_str(), grid.nx, grid.ny, grid.step, grid.x0, grid.y0, grid.orientations,
      entries.size(), grid.z);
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
      "build", "Build the image base for a sensor and a map (exact model), to flash to the robot");
  build->add_option("--sensor", b->sensor, "Sensor file (TOML)")->required();
  build->add_option("--map", b->map, "Map folder (its landmarks are used)")->required();
  build->add_option("-o,--output", b->output, "Base file to write")->required();
  build->add_option("--grid", b->grid, "Window size of the position grid, mm")
      ->capture_default_str();
  build->add_option("--orient-step", b->orientStep, "Orientation step, degrees (divides 360)")
      ->capture_default_str();
  build->add_option("--height", b->height, "Sensor (mirror apex) height above the floor, mm")
      ->capture_default_str();
  build->add_option("--area", b->area,
                    "Floor area XMIN,XMAX,YMIN,YMAX in mm (default: the landmarks' extent)");
  build->add_option("--threads", b->threads, "Worker threads")->capture_default_str();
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
