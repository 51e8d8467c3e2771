// The degraded frames of `syclop experiment robustness`: the table of degradations and their
// levels, how one frame's pose and degradation are drawn from the seed, and how it is rendered.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/result.hpp"
#include "syclop/algo/simulator/bvh.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop::cli {

// A synthetic X-corner pasted into a frame: a 2x2 checker that is no landmark.
struct FalseCorner {
  Vec2<double> centre = Vec2<double>::Zero();  // px, image frame
  double squarePx = 0;                         // side of one of its squares, px
  double angleRad = 0;                         // its turn in the image
};

// What a degradation sets on one frame, over the undegraded draw.
struct FrameDraw {
  Pose<double> truth;  // mm, radians; the pose at the frame's reference instant
  RenderOptions options;
  double contrastGrey = 0;  // the targets' bright - dark difference, grey levels (0: the map's)
  int hidden = 0;           // landmarks covered by a grey square
  int falseCorners = 0;     // false X-corners pasted
};

struct Degradation {
  const char* name;   // in --only and in the CSV
  const char* level;  // what a level is, with its unit (the charts' x axis)
  std::vector<double> levels;
  void (*apply)(double level, FrameDraw& draw, std::mt19937_64& rng);
};

// The degradations in the order they are run and reported.
const std::vector<Degradation>& robustnessDegradations();

// One frame of the experiment, everything random about it drawn before rendering, so that a
// frame depends on the seed alone (not on the thread count or the order of work).
struct FrameSpec {
  int degradation = 0;  // index into robustnessDegradations()
  int level = 0;        // index into its levels
  int frame = 0;        // 1.. within the level
  FrameDraw draw;
  std::vector<int> hidden;  // indices of the covered landmarks
  std::vector<FalseCorner> falseCorners;
};

// The undegraded camera of every frame: the recorded frames' (tests/data/frames/README.md).
RenderOptions robustnessBaseOptions(int supersample);

// Draws frame `frame` of a level: a random pose over paper-lab's free floor (x 600..2000,
// y 500..1500 mm, any rz, tilt <= 0.5 degrees, z 511.5 mm) where every landmark is usable
// (seen 80..245 px from the image centre, 25 px apart), then the degradation, then which
// landmarks to hide and where to paste the false X-corners (in the landmarks' ring of the
// image, 30 px from any landmark and from each other). Fails when no usable pose is found.
Result<FrameSpec> drawFrame(std::uint64_t seed, int degradation, int level, int frame,
                            const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                            int supersample);

// The renderers of the scenes the frames need: the map's, and the map's with its albedos pulled
// toward grey for each target contrast asked for.
class RobustnessScenes {
 public:
  // Refused when a contrast is asked for and the map has no "black" and "white" materials (the
  // targets').
  static Result<std::unique_ptr<RobustnessScenes>> create(const SensorParams<double>& sensor,
                                                          const Map& map,
                                                          std::span<const FrameSpec> specs);

  // Renders a frame: exposure, the occluders and false corners pasted into the scene's image
  // (before optics and sensor, as objects in the room would be), then optics and sensor.
  Image render(const FrameSpec& spec) const;

 private:
  struct Entry {
    double contrastGrey;
    std::unique_ptr<Bvh> bvh;
    std::unique_ptr<Renderer> renderer;
  };
  RobustnessScenes(const SensorParams<double>& sensor, std::vector<Landmark> landmarks)
      : model_(sensor), landmarks_(std::move(landmarks)) {}
  const Renderer& rendererFor(double contrastGrey) const;

  SensorModel<double> model_;
  std::vector<Landmark> landmarks_;
  std::vector<Entry> scenes_;
  // The false corners' greys: the targets' squares (paper-lab's when the map does not say).
  float darkGrey_ = 255 * 0.06f;
  float brightGrey_ = 255 * 0.88f;
};

}  // namespace syclop::cli
