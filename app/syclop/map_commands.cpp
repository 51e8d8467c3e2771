// `syclop map survey`: the landmark positions of a map refined by a bundle adjustment over frames
// taken at unknown poses (algo survey.hpp), written as a new map folder with a report;
// `syclop map check`: each frame localized with the map, and per landmark how far its image
// falls from where the map puts it, so that a moved or misplaced target stands out.
#include "map_commands.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli_common.hpp"
#include "coverage_command.hpp"
#include "locate_json.hpp"
#include "plot.hpp"
#include "syclop/algo/calibration/survey.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop::cli {

namespace {

// Every frame, read and checked against the sensor's size before any work is done.
Result<std::vector<Image>> loadFrames(const std::vector<std::string>& paths,
                                      const SensorParams<double>& sensor) {
  std::vector<Image> frames;
  for (const std::string& path : paths) {
    auto img = readImage(path);
    if (!img) return img.error();
    if (img->width() != sensor.width || img->height() != sensor.height)
      return Error{path + ": " + std::to_string(img->width()) + " x " +
                   std::to_string(img->height()) + " px, the sensor's frames are " +
                   std::to_string(sensor.width) + " x " + std::to_string(sensor.height)};
    frames.push_back(std::move(*img));
  }
  return frames;
}

// "1,5,9" -> indices of those landmark ids in `landmarks`; each must be in the map, once.
Result<std::vector<bool>> parseFixed(const std::string& text,
                                     const std::vector<Landmark>& landmarks,
                                     const std::string& mapDir) {
  std::vector<bool> fixed(landmarks.size(), false);
  std::stringstream in(text);
  int count = 0;
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const long id = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0')
      return Error{"--fixed '" + text + "': '" + item + "' is not a landmark id"};
    const auto it = std::find_if(landmarks.begin(), landmarks.end(),
                                 [id](const Landmark& l) { return l.id == id; });
    if (it == landmarks.end())
      return Error{"--fixed: landmark " + item + " is not in the map " + mapDir};
    const size_t index = size_t(it - landmarks.begin());
    if (fixed[index]) return Error{"--fixed: landmark " + item + " is named twice"};
    fixed[index] = true;
    ++count;
  }
  if (count < 3)
    return Error{"--fixed '" + text + "': at least three landmarks must be held fixed, got " +
                 std::to_string(count)};
  std::vector<Vec3<double>> points;
  for (size_t l = 0; l < landmarks.size(); ++l)
    if (fixed[l]) points.push_back(landmarks[l].position);
  const double spread = fixedLandmarkSpread(points);
  if (spread < SurveyOptions{}.minFixedSpreadMm) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  ": the fixed landmarks are nearly on one line (%.0f mm off it, at least %.0f "
                  "needed); choose ones well spread around the room",
                  spread, SurveyOptions{}.minFixedSpreadMm);
    return Error{"--fixed '" + text + "'" + buf};
  }
  return fixed;
}

// The localizer for a first pass with wide gates: a map tens of millimetres off puts a landmark
// pixels from its image, which the product's tight gates would refuse.
LocalizerConfig wideGates() {
  LocalizerConfig c;
  c.startGatePx = 60;
  c.matchGatePx = 25;
  c.solver.inlierThresholdPx = 25;
  c.solver.maxRmsPx = 15;
  c.solver.loss = RobustLoss::kCauchy;
  c.solver.lossScalePx = 5;
  return c;
}

// Localizes every frame (with `landmarks`) for the survey's start: its points and pose, and
// whether the localizer found any.
Result<std::vector<SurveyFrame>> firstPoses(const SensorParams<double>& sensor,
                                            const std::vector<Landmark>& landmarks,
                                            const std::vector<Image>& frames,
                                            std::vector<bool>* placed) {
  const SensorModel<double> model(sensor);
  const BaseGrid grid = gridForLandmarks(landmarks);
  const BaseGrid cells = cellsForGrid(grid);
  if (auto tooLarge = checkBaseSize(grid, cells, "the map's landmarks' extent",
                                    "survey a smaller room, or one part at a time"))
    return *tooLarge;
  const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
  // The landmarks as measured may be off by centimetres: the mirror alone decides what is seen.
  const ImageBase base =
      buildBaseParallel(model, landmarks, imageSight(model), grid, cells, threads, false);
  Localizer localizer(model, landmarks, base.view(), wideGates());
  std::vector<SurveyFrame> out(frames.size());
  placed->assign(frames.size(), false);
  for (size_t f = 0; f < frames.size(); ++f) {
    const LocalizeResult r = localizer.locate(frames[f].view());
    const auto points = localizer.lastPoints();
    out[f].points.assign(points.begin(), points.end());
    out[f].initialPose = r.pose;
    (*placed)[f] = r.valid;
  }
  return out;
}

struct SurveyArgs {
  std::string sensor, map, fixed, output;
  std::vector<std::string> frames;
};

// The report: per landmark its correction, sigma and frames; per frame its pose and residuals.
std::string surveyReport(const SurveyArgs& a, const std::vector<Landmark>& landmarks,
                         const SurveyOptions& options, const SurveyResult& r) {
  std::string out;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "survey of %s from %zu frames (%d used), %d inlier observations, RMS %.4f px, "
                "sigma %.4f px, %d iterations: %s\n\n",
                a.map.c_str(), a.frames.size(),
                int(std::count(r.frameUsed.begin(), r.frameUsed.end(), true)), r.inliers, r.rmsPx,
                r.sigmaPx, r.iterations, surveyStatusName(r.status));
  out += buf;
  out +=
      "  id  role      map x      map y      map z |     dx      dy      dz    |d| | sigma "
      "| frames  rms px\n";
  for (size_t l = 0; l < landmarks.size(); ++l) {
    const SurveyedLandmark& s = r.landmarks[l];
    const char* role = s.fixed ? "fixed" : s.surveyed ? "surveyed" : "unseen";
    std::snprintf(buf, sizeof buf,
                  "%4d  %-8s %9.1f  %9.1f  %9.1f | %6.2f  %6.2f  %6.2f  %5.2f | %5.2f | %6d  "
                  "%6.3f\n",
                  landmarks[l].id, role, landmarks[l].position.x(), landmarks[l].position.y(),
                  landmarks[l].position.z(), s.correction.x(), s.correction.y(), s.correction.z(),
                  s.correction.norm(), s.sigmaMm, s.frames, s.rmsPx);
    out += buf;
  }
  out += "\n(mm; sigma: the largest standard deviation of the surveyed position)\n\n";
  // What the landmarks' remaining uncertainty costs a pose, and what would bring it down.
  std::snprintf(buf, sizeof buf,
                "map cost: with these landmarks a pose's planar sigma is %.0f %% above what an "
                "exact map gives (at these frames, from the covariance).\n",
                100 * r.mapCost);
  out += buf;
  const int used = int(std::count(r.frameUsed.begin(), r.frameUsed.end(), true));
  if (r.mapCost > options.mapCostTarget) {
    std::snprintf(buf, sizeof buf,
                  "  More frames shrink it: about %d frames like these (%d more, from across the "
                  "room) bring it to %.0f %%.\n",
                  r.framesForTarget, std::max(r.framesForTarget - used, 0),
                  100 * options.mapCostTarget);
    out += buf;
  }
  out += "\nframes:\n";
  for (size_t f = 0; f < a.frames.size(); ++f) {
    const Pose<double>& p = r.poses[f];
    int seen = 0;
    double worst = 0;
    for (size_t k = 0; k < r.observations.size(); ++k) {
      if (r.observations[k].frame != int(f) || !r.inlier[k]) continue;
      ++seen;
      worst = std::max(worst, r.residualPx[k].norm());
    }
    std::snprintf(buf, sizeof buf,
                  "  %s: %s, pose %.1f, %.1f, %.1f mm, %.2f, %.2f, %.2f deg, %d landmarks, "
                  "worst residual %.3f px\n",
                  a.frames[f].c_str(), r.frameUsed[f] ? "used" : "not used", p.t.x(), p.t.y(),
                  p.t.z(), radToDeg(p.r.x()), radToDeg(p.r.y()), radToDeg(p.r.z()), seen, worst);
    out += buf;
  }
  return out;
}

// Every observation of the last association: where it was seen, its residual at the solution,
// whether it counted, and how far the landmark was from the frame's sensor.
std::string residualsCsv(const SurveyArgs& a, const std::vector<Landmark>& landmarks,
                         const SurveyResult& r) {
  std::string out = "frame,landmark,u,v,du,dv,inlier,distance_mm\n";
  char buf[256];
  for (size_t k = 0; k < r.observations.size(); ++k) {
    const SurveyObservation& o = r.observations[k];
    const Vec3<double> position = r.landmarks[size_t(o.landmark)].position;
    const double distance = (position - r.poses[size_t(o.frame)].t).head<2>().norm();
    std::snprintf(buf, sizeof buf, "%s,%d,%.4f,%.4f,%.4f,%.4f,%d,%.0f\n",
                  a.frames[size_t(o.frame)].c_str(), landmarks[size_t(o.landmark)].id, o.pixel.x(),
                  o.pixel.y(), r.residualPx[k].x(), r.residualPx[k].y(), r.inlier[k] ? 1 : 0,
                  distance);
    out += buf;
  }
  return out;
}

// The corrections on the floor plan, as `stem`.png and .svg.
Status plotCorrections(const std::string& stem, const Map& map, const SurveyResult& r) {
  double height = 0;
  double largest = 0;
  for (size_t l = 0; l < map.landmarks.size(); ++l) {
    height += map.landmarks[l].position.z() / double(map.landmarks.size());
    largest = std::max(largest, r.landmarks[l].correction.head<2>().norm());
  }
  // Arrows scaled so that the largest is about 300 mm long on the plan.
  const double scale = largest > 0 ? std::max(1.0, std::round(300 / largest)) : 1;
  char title[160];
  std::snprintf(title, sizeof title, "Landmark survey: corrections x %.0f on the floor plan",
                scale);
  Plot plot(title, "x (mm)", "y (mm)");
  plot.setEqualAspect(true);
  char wallLabel[64];
  std::snprintf(wallLabel, sizeof wallLabel, "scene at z = %.0f mm", height);
  plot.addSegments(sliceScene(map.scene, height), kPlotGrey, 1, wallLabel);
  std::vector<Vec2<double>> frames;
  for (size_t f = 0; f < r.poses.size(); ++f)
    if (r.frameUsed[f]) frames.push_back(r.poses[f].t.head<2>());
  plot.addPoints(frames, kPlotOrange, Marker::kCircle, 7, "frame poses (solved)");
  std::vector<Vec2<double>> fixed;
  std::vector<Vec2<double>> moved;
  std::vector<std::pair<Vec2<double>, Vec2<double>>> arrows;
  for (size_t l = 0; l < map.landmarks.size(); ++l) {
    const Vec2<double> at = map.landmarks[l].position.head<2>();
    plot.addText(at, std::to_string(map.landmarks[l].id));
    if (r.landmarks[l].fixed) {
      fixed.push_back(at);
      continue;
    }
    moved.push_back(at);
    arrows.emplace_back(at, at + scale * r.landmarks[l].correction.head<2>());
  }
  plot.addPoints(fixed, kPlotBlack, Marker::kSquare, 8, "fixed landmark");
  plot.addPoints(moved, kPlotBlue, Marker::kDot, 7, "landmark as measured");
  char arrowLabel[64];
  std::snprintf(arrowLabel, sizeof arrowLabel, "correction x %.0f (plan)", scale);
  plot.addArrows(arrows, kPlotRed, arrowLabel);
  plot.setNote("height corrections are in survey.txt; sigma of each position there too");
  return plot.write(stem);
}

Status makeDirectory(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) return Error{dir + ": exists and is not a folder"};
    return Ok{};
  }
  if (mkdir(dir.c_str(), 0755) != 0)
    return Error{dir + ": cannot create the folder (" + std::string(std::strerror(errno)) + ")"};
  return Ok{};
}

// The map's scene files, copied into the new map folder so that it is complete.
Status copySceneFiles(const std::string& from, const std::string& to) {
  for (const char* name : {"scene.obj", "scene.mtl", "floorplan.txt"}) {
    const std::string source = from + "/" + name;
    struct stat st {};
    if (stat(source.c_str(), &st) != 0) continue;
    auto bytes = readTextFile(source, "scene file");
    if (!bytes) return bytes.error();
    const Status written = writeFileAtomically(to + "/" + name, *bytes);
    if (!written) return written;
  }
  return Ok{};
}

int runSurvey(const SurveyArgs& a) {
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  const std::vector<Landmark>* landmarks = &map->landmarks;
  auto fixed = parseFixed(a.fixed, *landmarks, a.map);
  if (!fixed) return fail(fixed.error());
  auto frames = loadFrames(a.frames, *sensor);
  if (!frames) return fail(frames.error());
  struct stat st {};
  if (stat(a.output.c_str(), &st) == 0 && !S_ISDIR(st.st_mode))
    return fail(Error{a.output + ": exists and is not a folder"});

  // First pass: poses from the localizer with wide gates and the map as measured; then the
  // frames it could not place are localized again with the first survey's landmarks.
  std::vector<bool> placed;
  auto start = firstPoses(*sensor, *landmarks, *frames, &placed);
  if (!start) return fail(start.error());
  const SurveyOptions options;  // the survey's and its report's
  const LandmarkSurvey survey{SensorModel<double>(*sensor), options};
  SurveyResult result = survey.solve(*landmarks, *fixed, *start);
  if (std::count(result.frameUsed.begin(), result.frameUsed.end(), false) > 0 &&
      result.status == SurveyStatus::kOk) {
    std::vector<Landmark> better = *landmarks;
    for (size_t l = 0; l < better.size(); ++l) better[l].position = result.landmarks[l].position;
    std::vector<bool> placedAgain;
    auto again = firstPoses(*sensor, better, *frames, &placedAgain);
    if (!again) return fail(again.error());
    for (size_t f = 0; f < frames->size(); ++f)
      if (!result.frameUsed[f])
        (*start)[f].initialPose = (*again)[f].initialPose;
      else
        (*start)[f].initialPose = result.poses[f];
    result = survey.solve(*landmarks, *fixed, *start);
  }
  if (result.inliers == 0)
    return fail(Error{"no landmark of " + a.map + " was seen in any of the " +
                      std::to_string(frames->size()) + " frames"});
  if (result.status != SurveyStatus::kOk)
    return fail(Error{std::string("survey failed: ") + surveyStatusName(result.status) +
                      " (nothing written)"});

  std::vector<Landmark> surveyed = *landmarks;
  double maxCorrection = 0;
  double maxSigma = 0;
  for (size_t l = 0; l < surveyed.size(); ++l) {
    const SurveyedLandmark& s = result.landmarks[l];
    surveyed[l].position = s.position;
    maxCorrection = std::max(maxCorrection, s.correction.norm());
    if (!s.fixed) maxSigma = std::max(maxSigma, s.sigmaMm);
  }
  const std::string report = surveyReport(a, *landmarks, options, result);
  Status done = makeDirectory(a.output);
  if (done) done = copySceneFiles(a.map, a.output);
  if (done) done = writeFileAtomically(a.output + "/landmarks.csv", formatLandmarks(surveyed));
  if (done) done = writeFileAtomically(a.output + "/survey.txt", report);
  if (done)
    done = writeFileAtomically(a.output + "/survey-residuals.csv",
                               residualsCsv(a, *landmarks, result));
  if (done) done = plotCorrections(a.output + "/survey", *map, result);
  if (!done) return fail(done.error());
  std::fputs(report.c_str(), stdout);
  nlohmann::ordered_json summary;
  summary["landmarks"] = int(surveyed.size());
  summary["frames"] = int(std::count(result.frameUsed.begin(), result.frameUsed.end(), true));
  summary["rms_px"] = jsonNumber(result.rmsPx);
  summary["max_correction_mm"] = jsonNumber(maxCorrection);
  summary["max_sigma_mm"] = jsonNumber(maxSigma);
  summary["map_cost_pct"] = jsonNumber(100 * result.mapCost);
  summary["frames_for_10pct"] = result.framesForTarget;
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

struct CheckArgs {
  std::string sensor, map, base;
  std::vector<std::string> frames;
  double flagPx = 0.5;
};

// Where an observed pixel puts a landmark: the point of its reflected ray nearest to the map's
// position, minus that position (mm, world frame): the part of the misplacement the frame sees.
Vec3<double> offsetSeen(const SensorModel<double>& model, const Pose<double>& pose,
                        const Vec2<double>& pixel, const Vec3<double>& mapped) {
  Ray<double> ray;
  if (!backProject(model, PoseTransform<double>(pose), pixel, &ray))
    return Vec3<double>::Constant(std::numeric_limits<double>::quiet_NaN());
  const double along = (mapped - ray.origin).dot(ray.dir);
  return ray.origin + along * ray.dir - mapped;
}

int runCheck(const CheckArgs& a) {
  auto setup = loadLocalizer(a.sensor, a.map, a.base);
  if (!setup) return fail(setup.error());
  auto frames = loadFrames(a.frames, (*setup)->sensor);
  if (!frames) return fail(frames.error());
  Localizer& loc = *(*setup)->localizer;
  const std::vector<Landmark>& landmarks = (*setup)->landmarks;
  const SensorModel<double> model((*setup)->sensor);
  // The landmarks of a valid pose are paired with points at a gate wider than the solver's, so
  // that a landmark the solve left out as an outlier still shows how far off it is.
  constexpr double kCheckGatePx = 20;
  struct Tally {
    int frames = 0;
    Vec2<double> residualSum = Vec2<double>::Zero();
    double squaredSum = 0;
    Vec3<double> offsetSum = Vec3<double>::Zero();
    int offsets = 0;
  };
  std::vector<Tally> tally(landmarks.size());
  int localized = 0;
  double allSquared = 0;
  int all = 0;
  for (size_t f = 0; f < frames->size(); ++f) {
    const LocalizeResult r = loc.locate((*frames)[f].view());
    if (!r.valid) {
      std::printf("%s: not localized (%s)\n", a.frames[f].c_str(), localizeStatusName(r.status));
      continue;
    }
    ++localized;
    std::vector<SurveyObservation> matches;
    associateLandmarks(model, r.pose, landmarks, loc.lastPoints(), kCheckGatePx, int(f), &matches);
    const PoseTransform<double> tf(r.pose);
    for (const SurveyObservation& m : matches) {
      Vec2<double> projected;
      if (projectExact<double>(model, tf, landmarks[size_t(m.landmark)].position, &projected) !=
          Visibility::kSeen)
        continue;
      Tally& t = tally[size_t(m.landmark)];
      const Vec2<double> residual = m.pixel - projected;
      ++t.frames;
      t.residualSum += residual;
      t.squaredSum += residual.squaredNorm();
      allSquared += residual.squaredNorm();
      ++all;
      const Vec3<double> offset =
          offsetSeen(model, r.pose, m.pixel, landmarks[size_t(m.landmark)].position);
      if (offset.allFinite()) {
        t.offsetSum += offset;
        ++t.offsets;
      }
    }
  }
  std::printf(
      "\n  id  frames  mean residual px (du, dv)   |mean|   rms |  seen offset mm (dx, dy, dz)\n");
  nlohmann::ordered_json flagged = nlohmann::ordered_json::array();
  nlohmann::ordered_json unseen = nlohmann::ordered_json::array();
  for (size_t l = 0; l < landmarks.size(); ++l) {
    const Tally& t = tally[l];
    if (t.frames == 0) {
      std::printf("%4d  %6d  not seen in any localized frame\n", landmarks[l].id, 0);
      unseen.push_back(landmarks[l].id);
      continue;
    }
    const Vec2<double> mean = t.residualSum / t.frames;
    const Vec3<double> offset =
        t.offsets ? Vec3<double>(t.offsetSum / t.offsets) : Vec3<double>::Zero();
    const bool off = mean.norm() > a.flagPx;
    if (off) flagged.push_back(landmarks[l].id);
    std::printf("%4d  %6d  %+8.3f %+8.3f              %6.3f  %5.3f |  %+7.1f %+7.1f %+7.1f%s\n",
                landmarks[l].id, t.frames, mean.x(), mean.y(), mean.norm(),
                std::sqrt(t.squaredSum / t.frames), offset.x(), offset.y(), offset.z(),
                off ? "   <- stands out: moved or misplaced?" : "");
  }
  nlohmann::ordered_json summary;
  summary["frames"] = int(frames->size());
  summary["localized"] = localized;
  summary["landmarks"] = int(landmarks.size());
  summary["rms_px"] = jsonNumber(all ? std::sqrt(allSquared / all) : NAN);
  summary["flagged"] = flagged;
  summary["unseen"] = unseen;
  std::printf("%s\n", summary.dump().c_str());
  return localized == 0 ? kExitDataError : 0;
}

}  // namespace

void addMapCommands(CLI::App& app, std::function<int()>* run) {
  CLI::App* map = app.add_subcommand("map", "Set up and check a map");
  map->require_subcommand(1);

  auto s = std::make_shared<SurveyArgs>();
  CLI::App* survey = map->add_subcommand(
      "survey",
      "Refine the landmark positions of a map from frames taken anywhere in the room (bundle "
      "adjustment); writes a new map folder with landmarks.csv, survey.txt and survey.png/.svg");
  survey->add_option("--sensor", s->sensor, "Sensor file (TOML)")->required();
  survey->add_option("--map", s->map, "Map folder, landmarks as measured")->required();
  survey
      ->add_option("--fixed", s->fixed,
                   "Ids of the landmarks measured exactly, ID,ID,ID (at least three, spread)")
      ->required();
  survey->add_option("-o,--output", s->output, "Map folder to write")->required();
  survey->add_option("frames", s->frames, "Frames (PGM or PNG)")->required();
  survey->callback([s, run] { *run = [s] { return runSurvey(*s); }; });

  auto c = std::make_shared<CheckArgs>();
  CLI::App* check = map->add_subcommand(
      "check", "Localize frames with a map and report per landmark how far its images fall");
  check->add_option("--sensor", c->sensor, "Sensor file (TOML)")->required();
  check->add_option("--map", c->map, "Map folder")->required();
  check->add_option("--base", c->base, "Image base file (default: built in memory)");
  addNumberOption(check, "--flag-px", c->flagPx, "Mean residual that makes a landmark stand out",
                  NumberRange{0.01, 100, "px"})
      ->capture_default_str();
  check->add_option("frames", c->frames, "Frames (PGM or PNG)")->required();
  check->callback([c, run] { *run = [c] { return runCheck(*c); }; });

  addCoverageCommand(*map, run);
}

}  // namespace syclop::cli
