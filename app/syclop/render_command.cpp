// `syclop render --sensor FILE --map DIR --pose X,Y,Z,RX,RY,RZ -o OUT.{pgm,png}`: loads the
// sensor, the map and the camera, checks every option, then exposes the frame and writes it.
#include "render_command.hpp"

#include <functional>
#include <memory>
#include <thread>

#include "cli_common.hpp"
#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/camera_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop::cli {

namespace {

struct RenderArgs {
  std::string sensor, map, pose, output, camera, velocity, angularVelocity;
  // The options as given on the command line; only those given override the camera's.
  RenderOptions given;
  std::vector<std::function<void(RenderOptions&)>> overrides;
  bool exact = false;
  bool virtualPoint = false;
};

// "X,Y,Z" as three finite numbers; `option` names the flag, `units` the expected form.
Result<Vec3<double>> parseVec3(const std::string& text, const char* option, const char* units) {
  double v[3];
  std::string reason;
  if (!parseNumberList(text, ',', v, &reason))
    return Error{std::string(option) + " '" + text + "': " + reason + " (expected " + units + ")"};
  return Vec3<double>(v[0], v[1], v[2]);
}

// The options of a run: defaults, then the camera (file or profile), then what was given.
Result<RenderOptions> renderOptions(const RenderArgs& a) {
  RenderOptions o = a.given;  // what no camera can set: supersample, seed, threads
  if (!a.camera.empty()) {
    Result<RenderOptions> camera = loadCamera(a.camera, o);
    if (!camera) return camera.error();
    o = *camera;
  }
  for (const auto& override : a.overrides) override(o);
  if (!a.velocity.empty()) {
    auto v = parseVec3(a.velocity, "--velocity", "VX,VY,VZ in mm/s, world frame");
    if (!v) return v.error();
    o.motion.velocity = *v;
  }
  if (!a.angularVelocity.empty()) {
    auto w = parseVec3(a.angularVelocity, "--angular-velocity", "WX,WY,WZ in deg/s, world frame");
    if (!w) return w.error();
    o.motion.angularVelocity = *w * degToRad(1.0);
  }
  if (const auto bad = validateRenderOptions(o))
    return Error{std::string(bad->option) + ": " + bad->reason};
  return o;
}

int runRender(const RenderArgs& a) {
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  auto pose = parsePose(a.pose, "--pose");
  if (!pose) return fail(pose.error());
  auto options = renderOptions(a);
  if (!options) return fail(options.error());
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  options->model = a.virtualPoint ? ReflectionModel::kVirtualPoint : ReflectionModel::kExact;
  const Bvh bvh(map->scene);
  const Renderer renderer(*sensor, bvh);
  const Status written = writeImage(a.output, renderer.render(*pose, *options));
  if (!written) return fail(written.error());
  return 0;
}

// An option that a camera file or profile can also set: bound to its field of a.given, and
// copied over the camera's value only when given.
template <typename Field>
void addOverriding(CLI::App* cmd, RenderArgs& a, const std::string& name, Field field,
                   const std::string& help) {
  CLI::Option* opt = cmd->add_option(name, field(a.given), help)->capture_default_str();
  a.overrides.push_back([opt, field, &a](RenderOptions& o) {
    if (opt->count() > 0) field(o) = field(a.given);
  });
}
template <typename T>
void addCameraOption(CLI::App* cmd, RenderArgs& a, const std::string& name,
                     T RenderOptions::*member, const std::string& help) {
  addOverriding(
      cmd, a, name, [member](RenderOptions& o) -> T& { return o.*member; }, help);
}
template <typename T>
void addCameraOption(CLI::App* cmd, RenderArgs& a, const std::string& name,
                     T MotionOptions::*member, const std::string& help) {
  addOverriding(
      cmd, a, name, [member](RenderOptions& o) -> T& { return o.motion.*member; }, help);
}

}  // namespace

void addRenderCommand(CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<RenderArgs>();
  a->given.threads = int(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a synthetic frame of a map (exact reflection, SPEC §4) to PGM or PNG");
  cmd->add_option("--sensor", a->sensor, "Sensor file (TOML)")->required();
  cmd->add_option("--map", a->map,
                  "Map folder (floorplan.txt, or scene.obj, scene.mtl, landmarks.csv)")
      ->required();
  cmd->add_option("--pose", a->pose,
                  "Sensor pose X,Y,Z,RX,RY,RZ (mm, degrees; cone in world) at the middle of the "
                  "exposure (of the two fields when interlaced)")
      ->required();
  cmd->add_option("-o,--output", a->output, "Output image, .pgm (P5) or .png")->required();
  cmd->add_option("--supersample", a->given.supersample, "N x N samples per pixel, 1..16")
      ->capture_default_str();
  const std::string profiles = [] {
    std::string s;
    for (const std::string& p : cameraProfileNames()) s += (s.empty() ? "" : ", ") + p;
    return s;
  }();
  cmd->add_option("--camera", a->camera,
                  "Camera file (TOML, board/cameras/README.md) or built-in profile (" + profiles +
                      "); the options below given explicitly override it");
  // In the order physics applies them (algo/simulator/include/syclop/algo/simulator/renderer.hpp).
  cmd->add_option("--velocity", a->velocity,
                  "Linear velocity VX,VY,VZ of the sensor, mm/s, world frame, each -5000..5000 "
                  "(default 0,0,0)");
  cmd->add_option("--angular-velocity", a->angularVelocity,
                  "Angular velocity WX,WY,WZ of the sensor about its origin, deg/s, world frame, "
                  "each -720..720 (default 0,0,0)");
  addCameraOption(cmd, *a, "--exposure", &MotionOptions::exposureMs,
                  "Exposure time, ms, 0..100 (of each field when interlaced)");
  addCameraOption(cmd, *a, "--subposes", &MotionOptions::subposes,
                  "Poses averaged over the exposure for motion blur, 1..32");
  addCameraOption(cmd, *a, "--interlaced", &MotionOptions::interlaced,
                  "Interlaced fields: even rows exposed a field period before the odd rows "
                  "(true/false)");
  addCameraOption(cmd, *a, "--field-period", &MotionOptions::fieldPeriodMs,
                  "Time between the two fields, ms, 1..100 (PAL: 20)");
  addCameraOption(cmd, *a, "--blur", &RenderOptions::blurSigma,
                  "Optics blur, Gaussian sigma in pixels, 0..10");
  addCameraOption(cmd, *a, "--vignetting", &RenderOptions::vignetting,
                  "Share 0..1 of the natural cos^4 fall-off applied");
  addCameraOption(cmd, *a, "--vignetting-rim", &RenderOptions::vignettingRim,
                  "Or: relative illumination at the mirror rim's image, 0.05..1 (1: none)");
  addCameraOption(cmd, *a, "--gain", &RenderOptions::gain,
                  "Exposure gain (light collected relative to nominal), 0.01..10");
  addCameraOption(cmd, *a, "--shot-noise", &RenderOptions::shotNoise,
                  "Photon noise: electrons per grey level, 0 (none) or 0.1..10000");
  addCameraOption(cmd, *a, "--noise", &RenderOptions::noiseSigma,
                  "Read noise, Gaussian sigma in grey levels, 0..100");
  addCameraOption(cmd, *a, "--black-level", &RenderOptions::blackLevel,
                  "Black level added to the signal, grey levels, 0..100");
  addCameraOption(cmd, *a, "--white-level", &RenderOptions::whiteLevel,
                  "Saturation: the signal clipped at this grey level, 1..255");
  addCameraOption(cmd, *a, "--gamma", &RenderOptions::gamma,
                  "Gamma encoding exponent, out = 255 (in/255)^gamma, 0.2..5 (a camera: 0.4545)");
  addSeedOption(cmd, "--seed", a->given.seed, "Seed of the noise")->capture_default_str();
  cmd->add_option("--threads", a->given.threads,
                  "Threads, 1..256 (the image does not depend on it; default: all cores)");
  CLI::Option* exact =
      cmd->add_flag("--exact", a->exact, "Exact reflection about the cone normal (default)");
  cmd->add_flag("--virtual", a->virtualPoint,
                "The paper's virtual-point model instead, to show the difference")
      ->excludes(exact);
  cmd->callback([a, run] { *run = [a] { return runRender(*a); }; });
}

}  // namespace syclop::cli
