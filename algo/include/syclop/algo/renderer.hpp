// The simulator (paper §3): SYCLOP frames ray-traced from a 3-D map with the exact reflection
// physics of SPEC §4, then blurred, vignetted, noised and quantised like a camera's.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "syclop/algo/bvh.hpp"
#include "syclop/algo/exact_model.hpp"
#include "syclop/algo/image.hpp"

namespace syclop {

enum class ReflectionModel : std::uint8_t {
  kExact,         // reflection about the true cone normal at the mirror point (SPEC §4)
  kVirtualPoint,  // the paper's model (SPEC §3): each point mirrored at its own azimuth
};

// Pixels (i, j) with i0 <= i <= i1 and j0 <= j <= j1; empty when i1 < i0 or j1 < j0.
struct PixelWindow {
  int i0 = 0, j0 = 0, i1 = -1, j1 = -1;
  bool empty() const { return i1 < i0 || j1 < j0; }
};

struct RenderOptions {
  int supersample = 4;     // N x N samples per pixel (N-rooks pattern, see Renderer), 1..16
  double blurSigma = 0;    // optics blur, Gaussian sigma in pixels, 0..10 (0: none)
  double vignetting = 0;   // 0..1: share of the camera's natural cos^4 fall-off applied
  double noiseSigma = 0;   // additive Gaussian noise, grey levels, 0..100
  std::uint64_t seed = 0;  // of the noise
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
  int width = 0, height = 0;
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

  // Traced grey levels (supersampling only). Requires validateRenderOptions(o) to pass.
  GreyImage trace(const Pose<double>& pose, const RenderOptions& o) const;

  // Vignetting, blur, noise and 8-bit quantisation of a traced image, in that order.
  Image finish(const GreyImage& grey, const RenderOptions& o) const;

  Image render(const Pose<double>& pose, const RenderOptions& o) const {
    return finish(trace(pose, o), o);
  }

  const SensorModel<double>& model() const { return model_; }

  // The cone-frame mirror ray a sample at pixel coordinates px is traced along: interpolated
  // from the corners of its pixel as trace() does, or back-projected when exactSamples. False
  // when px sees the housing. For measuring the interpolation.
  bool sampleRay(const Vec2<double>& px, bool exactSamples, Ray<double>* cone) const;

 private:
  struct Workspace;
  // Traces pixel rows [j0, j1) into `out` (full frame, row-major).
  void traceRows(const PoseTransform<double>& pose, const RenderOptions& o, int j0, int j1,
                 Workspace& ws, float* out) const;
  // Traces the samples gathered in ws (their cone-frame mirror rays) into ws.samples.
  void traceExact(const PoseTransform<double>& pose, Workspace& ws) const;
  void traceVirtual(const PoseTransform<double>& pose, Workspace& ws) const;

  SensorModel<double> model_;
  const Bvh* bvh_;
  // Per row, the pixel columns [first, last] that can see the mirror (the rim's image plus a
  // margin); other pixels are black without tracing.
  std::vector<std::pair<int, int>> rowSpans_;
};

}  // namespace syclop
