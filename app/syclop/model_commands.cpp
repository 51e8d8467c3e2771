// `syclop project` and `syclop backproject`. All input is validated before anything is printed,
// so a bad line never leaves partial output behind.
#include "model_commands.hpp"

#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop::cli {

namespace {

struct ModelOptions {
  std::string sensor;
  std::string pose;
  bool exact = false;
};

// Reads stdin lines of `n` numbers each; the error names the line.
Result<std::vector<std::array<double, 3>>> readPoints(size_t n, const char* what) {
  std::vector<std::array<double, 3>> points;
  auto read = readStdinLines();
  if (!read) return read.error();
  const std::vector<std::string>& lines = *read;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::array<double, 3> v{};
    std::string reason;
    if (!parseNumberList(lines[i], ' ', std::span<double>(v.data(), n), &reason))
      return Error{"stdin:" + std::to_string(i + 1) + ": " + reason + " (expected '" + what + "')"};
    points.push_back(v);
  }
  return points;
}

struct Loaded {
  SensorModel<double> model;
  PoseTransform<double> pose;
};

Result<std::unique_ptr<Loaded>> load(const ModelOptions& o) {
  auto sensor = loadSensorFile(o.sensor);
  if (!sensor) return sensor.error();
  auto pose = parsePose(o.pose, "--pose");
  if (!pose) return pose.error();
  return std::make_unique<Loaded>(
      Loaded{SensorModel<double>(*sensor), PoseTransform<double>(*pose)});
}

int runProject(const ModelOptions& o) {
  auto loaded = load(o);
  if (!loaded) return fail(loaded.error());
  auto points = readPoints(3, "x y z");
  if (!points) return fail(points.error());
  const Loaded& l = **loaded;
  for (const auto& p : *points) {
    const Vec3<double> pw(p[0], p[1], p[2]);
    Vec2<double> px;
    const Visibility vis =
        o.exact ? projectExact(l.model, l.pose, pw, &px) : projectVirtual(l.model, l.pose, pw, &px);
    if (vis == Visibility::kSeen)
      std::printf("%.6f %.6f\n", px.x(), px.y());
    else
      std::printf("invalid\n");
  }
  return 0;
}

int runBackproject(const ModelOptions& o) {
  auto loaded = load(o);
  if (!loaded) return fail(loaded.error());
  auto pixels = readPoints(2, "u v");
  if (!pixels) return fail(pixels.error());
  const Loaded& l = **loaded;
  for (const auto& p : *pixels) {
    Ray<double> ray;
    if (backProject(l.model, l.pose, Vec2<double>(p[0], p[1]), &ray))
      std::printf("%.6f %.6f %.6f %.9f %.9f %.9f\n", ray.origin.x(), ray.origin.y(), ray.origin.z(),
                  ray.dir.x(), ray.dir.y(), ray.dir.z());
    else
      std::printf("invalid\n");
  }
  return 0;
}

void addCommonOptions(CLI::App* cmd, ModelOptions* o) {
  cmd->add_option("--sensor", o->sensor, "Sensor file (TOML)")->required();
  cmd->add_option("--pose", o->pose, "Sensor pose X,Y,Z,RX,RY,RZ (mm, degrees; cone in world)")
      ->required();
}

}  // namespace

void addModelCommands(CLI::App& app, std::function<int()>* run) {
  auto o = std::make_shared<ModelOptions>();
  CLI::App* project = app.add_subcommand(
      "project", "Project world points 'x y z' (mm, one per line on stdin) to pixels 'u v'");
  addCommonOptions(project, o.get());
  project->add_flag("--exact", o->exact,
                    "Use the exact reflection model instead of the virtual-point model");
  project->callback([o, run] { *run = [o] { return runProject(*o); }; });

  CLI::App* back = app.add_subcommand(
      "backproject",
      "Back-project pixels 'u v' (stdin) to 'ox oy oz dx dy dz': mirror point and reflected ray");
  addCommonOptions(back, o.get());
  back->callback([o, run] { *run = [o] { return runBackproject(*o); }; });
}

}  // namespace syclop::cli
