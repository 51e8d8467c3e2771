// `syclop render --sensor FILE --map DIR --pose X,Y,Z,RX,RY,RZ -o OUT.{pgm,png}`: loads the
// sensor and the map, checks every option, then traces the frame and writes it.
#include "render_command.hpp"

#include <memory>
#include <thread>

#include "cli_common.hpp"
#include "syclop/algo/renderer.hpp"
#include "syclop/hal/image_io.hpp"
#include "syclop/hal/map_file.hpp"
#include "syclop/hal/sensor_file.hpp"

namespace syclop::cli {

namespace {

struct RenderArgs {
  std::string sensor, map, pose, output;
  RenderOptions options;
  bool exact = false, virtualPoint = false;
};

int runRender(RenderArgs a) {
  auto sensor = loadSensorFile(a.sensor);
  if (!sensor) return fail(sensor.error());
  auto pose = parsePose(a.pose, "--pose");
  if (!pose) return fail(pose.error());
  if (const auto bad = validateRenderOptions(a.options))
    return fail(Error{std::string(bad->option) + ": " + bad->reason});
  auto map = loadMap(a.map);
  if (!map) return fail(map.error());
  a.options.model = a.virtualPoint ? ReflectionModel::kVirtualPoint : ReflectionModel::kExact;
  const Bvh bvh(map->scene);
  const Renderer renderer(*sensor, bvh);
  const Status written = writeImage(a.output, renderer.render(*pose, a.options));
  if (!written) return fail(written.error());
  return 0;
}

}  // namespace

void addRenderCommand(CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<RenderArgs>();
  a->options.threads = int(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a synthetic frame of a map (exact reflection, SPEC §4) to PGM or PNG");
  cmd->add_option("--sensor", a->sensor, "Sensor file (TOML)")->required();
  cmd->add_option("--map", a->map,
                  "Map folder (floorplan.txt, or scene.obj, scene.mtl, landmarks.csv)")
      ->required();
  cmd->add_option("--pose", a->pose, "Sensor pose X,Y,Z,RX,RY,RZ (mm, degrees; cone in world)")
      ->required();
  cmd->add_option("-o,--output", a->output, "Output image, .pgm (P5) or .png")->required();
  cmd->add_option("--supersample", a->options.supersample, "N x N samples per pixel")
      ->capture_default_str();
  cmd->add_option("--blur", a->options.blurSigma, "Optics blur, Gaussian sigma in pixels")
      ->capture_default_str();
  cmd->add_option("--vignetting", a->options.vignetting,
                  "Share 0..1 of the natural cos^4 fall-off applied")
      ->capture_default_str();
  cmd->add_option("--noise", a->options.noiseSigma, "Additive Gaussian noise, sigma in grey levels")
      ->capture_default_str();
  cmd->add_option("--seed", a->options.seed, "Seed of the noise")->capture_default_str();
  cmd->add_option("--threads", a->options.threads,
                  "Threads (the image does not depend on it; default: all cores)");
  CLI::Option* exact =
      cmd->add_flag("--exact", a->exact, "Exact reflection about the cone normal (default)");
  cmd->add_flag("--virtual", a->virtualPoint,
                "The paper's virtual-point model instead, to show the difference")
      ->excludes(exact);
  cmd->callback([a, run] { *run = [a] { return runRender(*a); }; });
}

}  // namespace syclop::cli
