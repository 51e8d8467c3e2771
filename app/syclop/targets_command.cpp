// `syclop targets --map DIR -o OUT.pdf [--paper a4|a3|letter]`: the square size of every
// landmark's target from the map, or from the range rule (target_size.hpp) when the map does
// not say; then the pages (target_sheet.hpp), written atomically, and one line per landmark
// saying which size it got and why.
#include "targets_command.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli_common.hpp"
#include "syclop/algo/matching/image_base.hpp"
#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "target_sheet.hpp"
#include "target_size.hpp"

namespace syclop::cli {

namespace {

// At 20 m the rule's squares take about 10 A4 pages a target (647 x 119 mm for paper-lab's
// sensor); a hall larger than that gives its squares' sizes in the map.
constexpr NumberRange kMaxRangeRange{100, 20000, "mm"};
constexpr NumberRange kSensorHeightRange{0, 10000, "mm"};

struct TargetsArgs {
  std::string map, output, sensor;
  std::string paper = "a4";
  RangeRule rule{kDefaultMaxRangeMm, kDefaultHeightMm};
};

// Every landmark's square: the map's, else the range rule's (which needs the sensor).
Result<std::vector<TargetSpec>> targetSpecs(const Map& map, const TargetsArgs& a) {
  std::optional<SensorModel<double>> sensor;
  std::vector<TargetSpec> specs;
  for (const Landmark& lm : map.landmarks) {
    TargetSpec spec;
    spec.landmark = lm;
    if (lm.squareWidthMm > 0 && lm.squareHeightMm > 0) {
      spec.squareWidthMm = lm.squareWidthMm;
      spec.squareHeightMm = lm.squareHeightMm;
      spec.sizeSource = "size from the map";
      specs.push_back(spec);
      continue;
    }
    if (a.sensor.empty())
      return Error{a.map + "/landmarks.csv: landmark " + std::to_string(lm.id) +
                   " has no square size (columns square_w,square_h) and no --sensor was given "
                   "for the range rule"};
    if (!sensor) {
      auto params = loadSensorFile(a.sensor);
      if (!params) return params.error();
      sensor.emplace(*params);
    }
    auto size = squareSizeForRange(*sensor, a.rule, lm);
    if (!size) return size.error();
    spec.squareWidthMm = size->widthMm;
    spec.squareHeightMm = size->heightMm;
    char rule[160];
    std::snprintf(rule, sizeof rule,
                  "size from the range rule: >= %g px at %g mm, sensor %g mm above the floor",
                  kMinSquarePx, a.rule.maxRangeMm, a.rule.sensorHeightMm);
    // The file's name only: the line has to fit across a portrait page.
    spec.sizeSource =
        std::string(rule) + " (" + std::filesystem::path(a.sensor).filename().string() + ")";
    specs.push_back(spec);
  }
  return specs;
}

int runTargets(const TargetsArgs& a) {
  const Paper* paper = findPaper(a.paper);
  if (paper == nullptr)
    return fail(Error{"--paper '" + a.paper + "': unknown paper (" + kPaperNames + ")"});
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  auto specs = targetSpecs(*map, a);
  if (!specs) return fail(specs.error());
  int pages = 0;
  auto pdf = drawTargetsPdf(*specs, *paper, "SYCLOP landmark targets: " + a.map, &pages);
  if (!pdf) return fail(pdf.error());
  const Status written = writeFileAtomically(a.output, *pdf);
  if (!written) return fail(written.error());
  for (const TargetSpec& s : *specs) {
    const TargetTile layout = tileTarget(*paper, s.squareWidthMm, s.squareHeightMm).front();
    std::printf("landmark %d: squares %.1f x %.1f mm, height %.1f mm, ", s.landmark.id,
                s.squareWidthMm, s.squareHeightMm, s.landmark.position.z());
    if (layout.rows * layout.cols == 1)
      std::printf("1 page");
    else
      std::printf("%d pages (%d x %d tiles)", layout.rows * layout.cols, layout.rows, layout.cols);
    std::printf(" %s: %s\n", layout.landscape ? "landscape" : "portrait", s.sizeSource.c_str());
  }
  std::printf("%s: %d pages, %s\n", a.output.c_str(), pages, paper->name.c_str());
  return 0;
}

}  // namespace

void addTargetsCommand(CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<TargetsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "targets", "Write every landmark's 2x2 checker target at true size to a PDF, to print");
  cmd->add_option("--map", a->map, "Map folder (scene.obj, scene.mtl, landmarks.csv)")->required();
  cmd->add_option("-o,--output", a->output, "Output PDF")->required();
  cmd->add_option("--paper", a->paper, std::string("Paper: ") + kPaperNames)->capture_default_str();
  cmd->add_option("--sensor", a->sensor,
                  "Sensor file (TOML) for the range rule; only read for landmarks whose square "
                  "size the map does not give");
  addNumberOption(cmd, "--max-range", a->rule.maxRangeMm,
                  "Range rule: the farthest horizontal distance a landmark is seen from",
                  kMaxRangeRange)
      ->capture_default_str();
  addNumberOption(cmd, "--sensor-height", a->rule.sensorHeightMm,
                  "Range rule: the sensor's (mirror apex) height above the floor",
                  kSensorHeightRange)
      ->capture_default_str();
  cmd->callback([a, run] { *run = [a] { return runTargets(*a); }; });
}

}  // namespace syclop::cli
