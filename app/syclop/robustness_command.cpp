// `syclop experiment robustness`: renders degraded frames of paper-lab at random poses (each
// degradation of robustness_frames.hpp at each of its levels), localizes each with no prior,
// sorts them into right, off, confident wrong and invalid, and writes robustness.csv, a chart
// per degradation, a table per level and a JSON summary line. A confident wrong pose is the one
// outcome the localizer must never give: any makes the exit code non-zero.
#include "robustness_command.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

#include "cli_common.hpp"
#include "locate_json.hpp"
#include "plot.hpp"
#include "robustness_frames.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop::cli {

namespace {

// Issue 12's bounds: right is within them; a valid pose beyond the wrong bounds is confident
// wrong; between them it is off.
constexpr double kRightMm = 5;
constexpr double kRightDeg = 0.1;
constexpr double kWrongMm = 50;
constexpr double kWrongDeg = 1;

struct RobustnessArgs {
  std::string sensor = "board/sensors/syclop-paper.toml";
  std::string map = "board/maps/paper-lab";
  std::string out = "out/robustness";
  std::string only;        // NAME[:LEVEL],...; empty: everything
  std::string saveFrames;  // a folder for the frames, their truth.csv and degradations.csv
  int frames = 20;         // per level
  std::uint64_t seed = 12;
  int threads = 1;
  int supersample = 2;
};

// 10000 per level is 460000 frames over the 46 levels, days of rendering: more than any sweep.
constexpr NumberRange kFramesRange{1, 10000, "frames per level", true};

enum class Outcome { kRight, kOff, kConfidentWrong, kInvalid };

const char* outcomeName(Outcome o) {
  switch (o) {
    case Outcome::kRight:
      return "right";
    case Outcome::kOff:
      return "off";
    case Outcome::kConfidentWrong:
      return "confident-wrong";
    case Outcome::kInvalid:
      return "invalid";
  }
  return "?";
}

struct FrameResult {
  LocalizeResult located;
  double ms = 0;
  double planarMm = 0;  // of a valid pose
  double heightMm = 0;  // |z error|
  double angleDeg = 0;  // the largest of |rx|, |ry|, |rz| error
  Outcome outcome = Outcome::kInvalid;
  std::string error;  // an image that could not be written
};

FrameResult classify(const LocalizeResult& r, const Pose<double>& truth, double ms) {
  FrameResult f;
  f.located = r;
  f.ms = ms;
  if (!r.valid) return f;
  f.planarMm = (r.pose.t - truth.t).head<2>().norm();
  f.heightMm = std::abs(r.pose.t.z() - truth.t.z());
  for (int k = 0; k < 3; ++k)
    f.angleDeg = std::max(f.angleDeg, std::abs(wrapDegrees(radToDeg(r.pose.r[k] - truth.r[k]))));
  const double mm = std::max(f.planarMm, f.heightMm);
  if (mm <= kRightMm && f.angleDeg <= kRightDeg)
    f.outcome = Outcome::kRight;
  else if (mm <= kWrongMm && f.angleDeg <= kWrongDeg)
    f.outcome = Outcome::kOff;
  else
    f.outcome = Outcome::kConfidentWrong;
  return f;
}

// The (degradation, level) pairs to run: "NAME" takes all its levels, "NAME:LEVEL" one.
Result<std::vector<std::pair<int, int>>> selectLevels(const std::string& only) {
  const auto& table = robustnessDegradations();
  std::vector<std::pair<int, int>> out;
  if (only.empty()) {
    for (size_t d = 0; d < table.size(); ++d)
      for (size_t l = 0; l < table[d].levels.size(); ++l) out.emplace_back(int(d), int(l));
    return out;
  }
  for (std::string_view item : splitFields(only, ',')) {
    const size_t colon = item.find(':');
    const std::string_view name = item.substr(0, colon);
    const auto it = std::find_if(table.begin(), table.end(),
                                 [&](const Degradation& d) { return name == d.name; });
    if (it == table.end()) {
      std::string names;
      for (const Degradation& d : table) names += (names.empty() ? "" : ", ") + std::string(d.name);
      return Error{"--only '" + std::string(item) + "': no such degradation (" + names + ")"};
    }
    const int d = int(it - table.begin());
    if (colon == std::string_view::npos) {
      for (size_t l = 0; l < it->levels.size(); ++l) out.emplace_back(d, int(l));
      continue;
    }
    double level = 0;
    std::string why;
    if (!parseNumberList(item.substr(colon + 1), ',', std::span<double>(&level, 1), &why))
      return Error{"--only '" + std::string(item) + "': " + why};
    const auto l = std::find_if(it->levels.begin(), it->levels.end(),
                                [&](double v) { return std::abs(v - level) < 1e-9; });
    if (l == it->levels.end()) {
      std::string levels;
      for (double v : it->levels) levels += (levels.empty() ? "" : ", ") + std::to_string(v);
      return Error{"--only '" + std::string(item) + "': not a level of " + it->name + " (" +
                   levels + ")"};
    }
    out.emplace_back(d, int(l - it->levels.begin()));
  }
  return out;
}

// The tally of one level or of more.
struct Tally {
  int frames = 0;
  int right = 0;
  int off = 0;
  int confidentWrong = 0;
  int invalid = 0;
  // Of the valid poses: the worst planar error and angle error (NaN, null in JSON, when none
  // is valid).
  double worstMm = NAN;
  double worstDeg = NAN;
  double msSum = 0;
  std::map<std::string, int> reasons;  // of the invalid frames

  void add(const FrameResult& f) {
    ++frames;
    msSum += f.ms;
    switch (f.outcome) {
      case Outcome::kRight:
        ++right;
        break;
      case Outcome::kOff:
        ++off;
        break;
      case Outcome::kConfidentWrong:
        ++confidentWrong;
        break;
      case Outcome::kInvalid:
        ++invalid;
        ++reasons[localizeStatusName(f.located.status)];
        break;
    }
    if (f.located.valid) {
      worstMm = std::isnan(worstMm) ? f.planarMm : std::max(worstMm, f.planarMm);
      worstDeg = std::isnan(worstDeg) ? f.angleDeg : std::max(worstDeg, f.angleDeg);
    }
  }
  double percent(int n) const { return frames ? 100.0 * n / frames : 0; }
  nlohmann::ordered_json json() const {
    nlohmann::ordered_json j;
    j["frames"] = frames;
    j["right"] = right;
    j["invalid"] = invalid;
    j["off"] = off;
    j["confident_wrong"] = confidentWrong;
    j["worst_mm"] = jsonNumber(worstMm, 3);
    return j;
  }
};

// The frames: drawn in order, rendered and localized on `threads` threads, one localizer each.
Result<std::vector<FrameResult>> runFrames(const RobustnessArgs& a,
                                           const std::vector<FrameSpec>& specs,
                                           const RobustnessScenes& scenes,
                                           const SensorParams<double>& sensor) {
  std::vector<std::unique_ptr<LoadedLocalizer>> engines;
  for (int t = 0; t < a.threads; ++t) {
    auto engine = loadLocalizer(sensor, a.map, "");
    if (!engine) return engine.error();
    engines.push_back(std::move(*engine));
  }
  std::vector<FrameResult> results(specs.size());
  std::atomic<size_t> next{0};
  const auto work = [&](Localizer& loc) {
    for (size_t k = next++; k < specs.size(); k = next++) {
      const Image img = scenes.render(specs[k]);
      const auto t0 = std::chrono::steady_clock::now();
      const LocalizeResult r = loc.locate(img.view());  // absolute: no prior
      const std::chrono::duration<double, std::milli> ms = std::chrono::steady_clock::now() - t0;
      results[k] = classify(r, specs[k].draw.truth, ms.count());
      if (a.saveFrames.empty()) continue;
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%02zu.png", k + 1);
      const Status written = writeImage(a.saveFrames + name, img);
      if (!written) results[k].error = written.error().message;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < a.threads; ++t) pool.emplace_back(work, std::ref(*engines[t]->localizer));
  work(*engines[0]->localizer);
  for (std::thread& t : pool) t.join();
  for (const FrameResult& r : results)
    if (!r.error.empty()) return Error{r.error};
  return results;
}

std::string csvRows(const std::vector<FrameSpec>& specs, const std::vector<FrameResult>& results) {
  std::string csv =
      "degradation,level,frame,truth_x_mm,truth_y_mm,truth_z_mm,truth_rx_deg,truth_ry_deg,"
      "truth_rz_deg,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,valid,status,planar_err_mm,z_err_mm,"
      "angle_err_deg,class,ms\n";
  const auto& table = robustnessDegradations();
  for (size_t k = 0; k < specs.size(); ++k) {
    const FrameSpec& s = specs[k];
    const FrameResult& f = results[k];
    const Degradation& d = table[size_t(s.degradation)];
    const Pose<double>& t = s.draw.truth;
    char line[400];
    std::snprintf(line, sizeof line, "%s,%g,%d,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,", d.name,
                  d.levels[size_t(s.level)], s.frame, t.t.x(), t.t.y(), t.t.z(), radToDeg(t.r.x()),
                  radToDeg(t.r.y()), radToDeg(t.r.z()));
    csv += line;
    const Pose<double>& p = f.located.pose;
    if (f.located.valid)
      std::snprintf(line, sizeof line, "%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,1,%s,%.3f,%.3f,%.4f,",
                    p.t.x(), p.t.y(), p.t.z(), radToDeg(p.r.x()), radToDeg(p.r.y()),
                    radToDeg(p.r.z()), localizeStatusName(f.located.status), f.planarMm, f.heightMm,
                    f.angleDeg);
    else  // an invalid pose is no result: its fields stay empty
      std::snprintf(line, sizeof line, ",,,,,,0,%s,,,,", localizeStatusName(f.located.status));
    csv += line;
    std::snprintf(line, sizeof line, "%s,%.2f\n", outcomeName(f.outcome), f.ms);
    csv += line;
  }
  return csv;
}

// The chart of one degradation: the share of right, off, confident wrong and invalid frames at
// each level, the worst planar error written beside the right ones.
Status chart(const Degradation& d, const std::vector<Tally>& levels, int framesPerLevel,
             const std::string& stem) {
  std::vector<Vec2<double>> right;
  std::vector<Vec2<double>> off;
  std::vector<Vec2<double>> wrong;
  std::vector<Vec2<double>> invalid;
  Plot plot("Robustness to " + std::string(d.name) + ": frames of paper-lab at random poses",
            d.level, "frames (%)");
  for (size_t l = 0; l < d.levels.size(); ++l) {
    const Tally& t = levels[l];
    if (t.frames == 0) continue;  // not run (--only)
    const double x = d.levels[l];
    right.emplace_back(x, t.percent(t.right));
    off.emplace_back(x, t.percent(t.off));
    wrong.emplace_back(x, t.percent(t.confidentWrong));
    invalid.emplace_back(x, t.percent(t.invalid));
    char worst[40];
    std::snprintf(worst, sizeof worst, "worst %.2f mm", t.worstMm);
    if (t.right + t.off + t.confidentWrong > 0)
      plot.addText({x, t.percent(t.right)}, worst, kPlotGreen);
  }
  plot.addLine(right, kPlotGreen, 2, "");
  plot.addPoints(right, kPlotGreen, Marker::kCircle, 9, "right (5 mm, 0.1 deg)");
  plot.addLine(invalid, kPlotOrange, 1.5, "", true);
  plot.addPoints(invalid, kPlotOrange, Marker::kSquare, 8, "invalid (refused)");
  plot.addLine(off, kPlotBlue, 1.5, "", true);
  plot.addPoints(off, kPlotBlue, Marker::kDot, 6, "valid, off (<= 50 mm, 1 deg)");
  plot.addPoints(wrong, kPlotRed, Marker::kCross, 10, "confident wrong");
  char note[200];
  std::snprintf(note, sizeof note,
                "%d frames per level, localized with no prior; confident wrong: a valid pose "
                "more than %.0f mm or %.0f deg off",
                framesPerLevel, kWrongMm, kWrongDeg);
  plot.setNote(note);
  return plot.write(stem, 1000, 600);
}

// truth.csv (hal/truth_file.hpp) and degradations.csv (`frame,degradation,level`) of the frames
// --save-frames wrote, numbered 1.. in the order run.
Status saveTruth(const std::string& dir, const std::vector<FrameSpec>& specs) {
  const auto& table = robustnessDegradations();
  std::string truth = "frame,x,y,z,rx,ry,rz\n";
  std::string kinds = "frame,degradation,level\n";
  for (size_t k = 0; k < specs.size(); ++k) {
    const Pose<double>& t = specs[k].draw.truth;
    const Degradation& d = table[size_t(specs[k].degradation)];
    char line[200];
    std::snprintf(line, sizeof line, "%zu,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f\n", k + 1, t.t.x(), t.t.y(),
                  t.t.z(), radToDeg(t.r.x()), radToDeg(t.r.y()), radToDeg(t.r.z()));
    truth += line;
    std::snprintf(line, sizeof line, "%zu,%s,%g\n", k + 1, d.name,
                  d.levels[size_t(specs[k].level)]);
    kinds += line;
  }
  const Status savedTruth = writeFileAtomically(dir + "/truth.csv", truth);
  if (!savedTruth) return savedTruth;
  return writeFileAtomically(dir + "/degradations.csv", kinds);
}

// `v` with `decimals` decimals, or "-" when there is none (no valid pose).
std::string fixedOrDash(double v, int decimals) {
  if (std::isnan(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

std::string reasonsText(const Tally& t) {
  std::string s;
  for (const auto& [reason, n] : t.reasons)
    s += (s.empty() ? "" : ", ") + reason + " " + std::to_string(n);
  return s;
}

// The counts per level, per degradation and over all.
struct Tallies {
  std::vector<std::vector<Tally>> byLevel;
  std::vector<Tally> byDegradation;
  Tally all;
};

Tallies tally(const std::vector<FrameSpec>& specs, const std::vector<FrameResult>& results) {
  const auto& table = robustnessDegradations();
  Tallies t;
  t.byLevel.resize(table.size());
  for (size_t d = 0; d < table.size(); ++d) t.byLevel[d].resize(table[d].levels.size());
  t.byDegradation.resize(table.size());
  for (size_t k = 0; k < specs.size(); ++k) {
    const size_t d = size_t(specs[k].degradation);
    t.byLevel[d][size_t(specs[k].level)].add(results[k]);
    t.byDegradation[d].add(results[k]);
    t.all.add(results[k]);
  }
  return t;
}

// The table per level on stdout and a chart per degradation; returns the JSON summary's
// by_degradation.
Result<nlohmann::ordered_json> report(const RobustnessArgs& a, const Tallies& tallies) {
  const auto& table = robustnessDegradations();
  std::printf("%-14s %8s %6s %6s %5s %6s %8s %9s %9s %7s  %s\n", "degradation", "level", "frames",
              "right", "off", "wrong", "invalid", "worst_mm", "worst_deg", "ms", "invalid because");
  nlohmann::ordered_json byDegradation = nlohmann::ordered_json::object();
  for (size_t d = 0; d < table.size(); ++d) {
    if (tallies.byDegradation[d].frames == 0) continue;
    nlohmann::ordered_json levels = nlohmann::ordered_json::array();
    for (size_t l = 0; l < table[d].levels.size(); ++l) {
      const Tally& t = tallies.byLevel[d][l];
      if (t.frames == 0) continue;
      std::printf("%-14s %8g %6d %6d %5d %6d %8d %9s %9s %7.1f  %s\n", table[d].name,
                  table[d].levels[l], t.frames, t.right, t.off, t.confidentWrong, t.invalid,
                  fixedOrDash(t.worstMm, 3).c_str(), fixedOrDash(t.worstDeg, 4).c_str(),
                  t.msSum / t.frames, reasonsText(t).c_str());
      nlohmann::ordered_json j = t.json();
      j["level"] = table[d].levels[l];
      levels.push_back(j);
    }
    const Status plotted = chart(table[d], tallies.byLevel[d], a.frames,
                                 a.out + "/robustness-" + std::string(table[d].name));
    if (!plotted) return plotted.error();
    nlohmann::ordered_json j = tallies.byDegradation[d].json();
    j["levels"] = levels;
    byDegradation[table[d].name] = j;
  }
  return byDegradation;
}

int runRobustness(const RobustnessArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  auto selected = selectLevels(a.only);
  if (!selected) return fail(selected.error());
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  const SensorModel<double> model(*sensor);

  std::vector<FrameSpec> specs;
  for (const auto& [d, l] : *selected)
    for (int f = 1; f <= a.frames; ++f) {
      auto spec = drawFrame(a.seed, d, l, f, model, map->landmarks, a.supersample);
      if (!spec) return fail(spec.error());
      specs.push_back(std::move(*spec));
    }
  auto scenes = RobustnessScenes::create(*sensor, *map, specs);
  if (!scenes) return fail(scenes.error());
  mkdir(a.out.c_str(), 0755);  // an existing folder is fine; a failure shows when writing
  if (!a.saveFrames.empty()) mkdir(a.saveFrames.c_str(), 0755);
  auto results = runFrames(a, specs, **scenes, *sensor);
  if (!results) return fail(results.error());

  const Status written = writeFileAtomically(a.out + "/robustness.csv", csvRows(specs, *results));
  if (!written) return fail(written.error());
  if (!a.saveFrames.empty()) {
    const Status saved = saveTruth(a.saveFrames, specs);
    if (!saved) return fail(saved.error());
  }
  const Tallies tallies = tally(specs, *results);
  auto byDegradation = report(a, tallies);
  if (!byDegradation) return fail(byDegradation.error());
  const std::chrono::duration<double> seconds = std::chrono::steady_clock::now() - start;
  std::printf("wrote %s/robustness.csv and robustness-NAME.png/.svg per degradation\n",
              a.out.c_str());
  nlohmann::ordered_json j = tallies.all.json();
  j["seconds"] = jsonNumber(seconds.count(), 1);
  j["by_degradation"] = *byDegradation;
  std::printf("%s\n", j.dump().c_str());
  return tallies.all.confidentWrong == 0 ? 0 : kExitDataError;
}

}  // namespace

void addRobustnessCommand(CLI::App& experiment, std::function<int()>* run) {
  auto a = std::make_shared<RobustnessArgs>();
  a->threads = int(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* cmd = experiment.add_subcommand(
      "robustness",
      "Degraded frames of paper-lab at random poses (exposure, contrast, vignetting, noise, dim "
      "camera, motion blur, interlacing, tilt, height, occluded landmarks, false X-corners), "
      "each localized; exit 1 if any valid pose is more than 50 mm or 1 deg off");
  cmd->add_option("--out", a->out, "Folder for robustness.csv and the charts")
      ->capture_default_str();
  addNumberOption(cmd, "--frames", a->frames, "Frames per level", kFramesRange)
      ->capture_default_str();
  addSeedOption(cmd, "--seed", a->seed, "Seed of the poses, degradations and noise")
      ->capture_default_str();
  addNumberOption(cmd, "--threads", a->threads, "Threads (the results do not depend on it)",
                  kThreadsRange)
      ->capture_default_str();
  addNumberOption(cmd, "--supersample", a->supersample, "N x N samples per pixel",
                  kSupersampleRange)
      ->capture_default_str();
  cmd->add_option("--only", a->only,
                  "Degradations to run, NAME or NAME:LEVEL, comma-separated (default: all)");
  cmd->add_option("--save-frames", a->saveFrames,
                  "Also write the frames to this folder as frame_NN.png with truth.csv and "
                  "degradations.csv (recorded test frames)");
  cmd->add_option("--sensor", a->sensor, "Sensor file")->capture_default_str();
  cmd->add_option("--map", a->map, "Map folder (needs the 'black' and 'white' materials)")
      ->capture_default_str();
  cmd->callback([a, run] { *run = [a] { return runRobustness(*a); }; });
}

}  // namespace syclop::cli
