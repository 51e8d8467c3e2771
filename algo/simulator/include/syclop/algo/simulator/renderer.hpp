// The simulator (paper §3): SYCLOP frames ray-traced from a 3-D map with the exact reflection
// physics of SPEC §4, then put through a camera in the order physics applies its effects:
//
//   1. scene radiance: trace() at one pose
//   2. motion: the mean of traces at sub-poses spread over the exposure; an interlaced frame
//      takes its even and odd rows from two such exposures a field period apart (expose())
//   3. optics: blur, then vignetting (finish())
//   4. sensor: exposure gain, shot noise, read noise, black level, saturation, gamma encoding,
//      8-bit quantisation (applySensorResponse() in sensor_response.hpp, called by finish())
//
// With every camera option at its default each step is the identity and a frame is exactly the
// traced, blurred, read-noised and quantised frame of the recorded data (tests/data/frames).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/simulator/bvh.hpp"

namespace syclop {

enum class ReflectionModel : std::uint8_t {
  kExact,         // reflection about the true cone normal at the mirror point (SPEC §4)
  kVirtualPoint,  // the paper's model (SPEC §3): each point mirrored at its own azimuth
};

// Pixels (i, j) with i0 <= i <= i1 and j0 <= j <= j1; empty when i1 < i0 or j1 < j0.
struct PixelWindow {
  int i0 = 0;
  int j0 = 0;
  int i1 = -1;
  int j1 = -1;
  bool empty() const { return i1 < i0 || j1 < j0; }
};

// The sensor's motion during a frame, for motion blur and interlacing. The given pose is the
// pose at the frame's reference instant t = 0: the middle of the exposure, or for interlaced
// frames the instant halfway between the two fields' middles; it stays the frame's truth.
struct MotionOptions {
  // Of the cone frame's origin, mm/s, world frame; each component -5000..5000.
  Vec3<double> velocity = Vec3<double>::Zero();
  // Rad/s, world frame, about the cone frame's origin: R(t) = exp([w t]) R(0); each component
  // -4 pi..4 pi (720 deg/s). A robot turning on the floor has only the z component.
  Vec3<double> angularVelocity = Vec3<double>::Zero();
  double exposureMs = 0;      // exposure time of a field (of the frame when not interlaced), 0..100
  int subposes = 8;           // poses averaged over an exposure, 1..32 (one when nothing moves)
  bool interlaced = false;    // even rows exposed at t = -fieldPeriod/2, odd rows at +fieldPeriod/2
  double fieldPeriodMs = 20;  // 1..100; 20 ms for a PAL CCD (50 fields/s)

  bool moving() const { return !velocity.isZero(0) || !angularVelocity.isZero(0); }
};

struct RenderOptions {
  int supersample = 4;  // N x N samples per pixel (N-rooks pattern, see Renderer), 1..16
  MotionOptions motion;
  // Optics.
  double blurSigma = 0;   // optics blur, Gaussian sigma in pixels, 0..10 (0: none)
  double vignetting = 0;  // 0..1: share of the camera's natural cos^4 fall-off applied
  // Or the vignetting given as the relative illumination at the image of the mirror's rim,
  // 0.05..1 (1: none): the cos^4 fall-off scaled to reach it there. Not with `vignetting`.
  double vignettingRim = 1;
  // Sensor, in the order applied (see sensor_response.hpp); grey levels are those of the
  // linear signal before gamma encoding.
  double gain = 1;          // exposure relative to the nominal (light collected), 0.01..10
  double shotNoise = 0;     // photon noise: electrons per grey level, 0 (none) or 0.1..10000
  double noiseSigma = 0;    // read noise: additive Gaussian, sigma in grey levels, 0..100
  double blackLevel = 0;    // offset added to the signal, grey levels, 0..100
  double whiteLevel = 255;  // saturation: the signal is clipped to 0..whiteLevel, 1..255
  double gamma = 1;         // encoding exponent: out = 255 (in/255)^gamma, 0.2..5; a camera: 1/2.2
  std::uint64_t seed = 0;   // of the noise
  ReflectionModel model = ReflectionModel::kExact;
  int threads = 1;  // rows shared among this many threads (1..256); the output never depends on it
  // Back-project every sample exactly, instead of only the pixel corners with the samples
  // inside a pixel interpolated from them (see Renderer). About 4x slower; for checking.
  bool exactSamples = false;
  // Trace only these pixels (the rest stay black), for crops and quick measurements; empty:
  // the whole frame. Pixel values inside do not depend on the window.
  PixelWindow window;
};

// What is wrong with a set of options: the option's name (as on the command line) and why.
struct RenderOptionError {
  const char* option;
  const char* reason;
};
std::optional<RenderOptionError> validateRenderOptions(const RenderOptions& o);

// Grey levels 0..255 in float, row-major, as traced: before optics and sensor effects.
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<float> pixels;

  float at(int i, int j) const { return pixels[size_t(j) * size_t(width) + size_t(i)]; }
};

// Renders frames of one sensor in one scene. Pixel (i, j) (SPEC §2 pixel convention) averages
// N x N samples at (i - 1/2 + (a + (b + 1/2)/N)/N, j - 1/2 + (b + (a + 1/2)/N)/N), a, b = 0..N-1:
// a grid sheared so that every sample has a column and a row of its own, which resolves edges
// along the pixel grid N times finer than a regular grid would. A sample whose camera ray
// misses the mirror, or whose reflected ray meets nothing, is black.
//
// Exact back-projection (SPEC §4) costs as much as tracing the ray, so in exact mode it is done
// at the pixel corners, and a sample's mirror point and direction are interpolated bilinearly
// from its pixel's four corners. Where the ray field bends fast, near the image of the apex
// (its singularity) and across the rim, the samples are back-projected one by one instead;
// the split is chosen so that an interpolated ray is within 0.005 px of the exact one, which
// the test suite checks over the whole mirror. The samples of a pixel are traced as one packet.
//
// The virtual-point model's "rays" are curves; each sample is traced as a short fixed-point
// iteration of straight rays (see traceVirtual), also in packets. Noise is drawn per pixel from a
// counter-based hash of (seed, pixel index), so neither the thread count nor the order of work
// changes a single byte. The renderer borrows the BVH.
class Renderer {
 public:
  Renderer(const SensorParams<double>& sensor, const Bvh& scene);

  // Traced grey levels (supersampling only) at one pose. Requires validateRenderOptions(o).
  GreyImage trace(const Pose<double>& pose, const RenderOptions& o) const {
    return traceRowsOf(pose, o, -1);
  }

  // The frame's exposure: trace(pose) when nothing moves and the frame is not interlaced (at no
  // extra cost); else each exposure is the mean of o.motion.subposes traces at
  // poseAt(pose, o.motion, tc + T ((k + 1/2) / S - 1/2)), k = 0..S-1, about its middle tc
  // (tc = 0, or -P/2 for the even rows and +P/2 for the odd rows of an interlaced frame).
  GreyImage expose(const Pose<double>& pose, const RenderOptions& o) const;

  // The pose at tMs milliseconds from the reference instant (see MotionOptions).
  static Pose<double> poseAt(const Pose<double>& pose, const MotionOptions& m, double tMs);

  // Optics (blur, then vignetting) and the sensor (applySensorResponse) on an exposure.
  Image finish(const GreyImage& grey, const RenderOptions& o) const;

  Image render(const Pose<double>& pose, const RenderOptions& o) const {
    return finish(expose(pose, o), o);
  }

  const SensorModel<double>& model() const { return model_; }

  // The cone-frame mirror ray a sample at pixel coordinates px is traced along: interpolated
  // from the corners of its pixel as trace() does, or back-projected when exactSamples. False
  // when px sees the housing. For measuring the interpolation.
  bool sampleRay(const Vec2<double>& px, bool exactSamples, Ray<double>* cone) const;

 private:
  struct Workspace;
  // Traces the rows of parity rowParity (0 even, 1 odd; -1 all), the others left black.
  GreyImage traceRowsOf(const Pose<double>& pose, const RenderOptions& o, int rowParity) const;
  // The mean of the traces over one exposure centred at tcMs, of the rows of rowParity, added
  // into `out`.
  void exposeRows(const Pose<double>& pose, const RenderOptions& o, double tcMs, int rowParity,
                  GreyImage& out) const;
  // Traces pixel rows [j0, j1) of parity rowParity (-1: all) into `out` (full frame, row-major).
  void traceRows(const PoseTransform<double>& pose, const RenderOptions& o, int rowParity, int j0,
                 int j1, Workspace& ws, float* out) const;
  // Traces the samples gathered in ws (their cone-frame mirror rays) into ws.samples.
  void traceExact(const PoseTransform<double>& pose, Workspace& ws) const;
  void traceVirtual(const PoseTransform<double>& pose, Workspace& ws) const;

  SensorModel<double> model_;
  const Bvh* bvh_;
  // Per row, the pixel columns [first, last] that can see the mirror (the rim's image plus a
  // margin); other pixels are black without tracing.
  std::vector<std::pair<int, int>> rowSpans_;
  // The mean cos^4 of the chief rays at the image of the mirror's rim: the natural vignetting
  // there, which vignettingRim is scaled against (1 when the rim is not all in front).
  double rimCos4_ = 1;
};

}  // namespace syclop
