// Frame rendering: per-sample exact (or virtual-point) reflection traced through the BVH, rows
// spread over threads, sub-poses averaged over the exposure, then the optics.
#include "syclop/algo/simulator/renderer.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/simulator/sensor_response.hpp"

namespace syclop {

namespace {

bool within(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

bool componentsWithin(const Vec3<double>& v, double limit) {
  return within(v.x(), -limit, limit) && within(v.y(), -limit, limit) &&
         within(v.z(), -limit, limit);
}

}  // namespace

// The ranges are those of the command line and the camera file (board/cameras/README.md).
std::optional<RenderOptionError> validateRenderOptions(const RenderOptions& o) {
  using E = RenderOptionError;
  const MotionOptions& m = o.motion;
  if (o.supersample < 1 || o.supersample > 16) return E{"--supersample", "must be 1..16"};
  if (!componentsWithin(m.velocity, 5000))
    return E{"--velocity", "each component must be -5000..5000 mm/s"};
  if (!componentsWithin(m.angularVelocity, degToRad(720.0)))
    return E{"--angular-velocity", "each component must be -720..720 deg/s"};
  if (!within(m.exposureMs, 0, 100)) return E{"--exposure", "must be 0..100 ms"};
  if (m.subposes < 1 || m.subposes > 32) return E{"--subposes", "must be 1..32"};
  if (!within(m.fieldPeriodMs, 1, 100)) return E{"--field-period", "must be 1..100 ms"};
  if (!within(o.blurSigma, 0, 10)) return E{"--blur", "must be 0..10 pixels"};
  if (!within(o.vignetting, 0, 1)) return E{"--vignetting", "must be 0..1"};
  if (!within(o.vignettingRim, 0.05, 1)) return E{"--vignetting-rim", "must be 0.05..1"};
  if (o.vignetting > 0 && o.vignettingRim < 1)
    return E{"--vignetting-rim", "give --vignetting or --vignetting-rim, not both"};
  if (!within(o.gain, 0.01, 10)) return E{"--gain", "must be 0.01..10"};
  if (!(o.shotNoise == 0 || within(o.shotNoise, 0.1, 10000)))
    return E{"--shot-noise", "must be 0 (none) or 0.1..10000 electrons per grey level"};
  if (!within(o.noiseSigma, 0, 100)) return E{"--noise", "must be 0..100 grey levels"};
  if (!within(o.blackLevel, 0, 100)) return E{"--black-level", "must be 0..100 grey levels"};
  if (!within(o.whiteLevel, 1, 255)) return E{"--white-level", "must be 1..255 grey levels"};
  if (!within(o.gamma, 0.2, 5)) return E{"--gamma", "must be 0.2..5"};
  if (o.threads < 1 || o.threads > 256) return E{"--threads", "must be 1..256"};
  return std::nullopt;
}

Renderer::Renderer(const SensorParams<double>& sensor, const Bvh& scene)
    : model_(sensor), bvh_(&scene) {
  // The mirror's image is bounded by the image of its rim, seen directly by the camera.
  const SensorParams<double>& p = model_.params();
  constexpr int kRimPoints = 4096;
  std::vector<Vec2<double>> rim;
  for (int k = 0; k < kRimPoints; ++k) {
    const double phi = 2 * kPi<double> * k / kRimPoints;
    const Vec3<double> xc(p.mirrorRadius * std::cos(phi), p.mirrorRadius * std::sin(phi),
                          p.mirrorHeight);
    Vec2<double> px;
    if (projectPinhole(p, model_.coneToCamera(xc), &px)) rim.push_back(px);
  }
  rowSpans_.assign(size_t(p.height), {0, -1});
  double cos4 = 0;
  for (const Vec2<double>& px : rim) {
    Vec3<double> ray;
    if (!unprojectPinhole(p, px, &ray)) continue;
    const double cos2 = 1.0 / ray.squaredNorm();
    cos4 += cos2 * cos2 / double(kRimPoints);
  }
  if (rim.size() != size_t(kRimPoints)) {
    // A rim partly behind the camera is not a SYCLOP; trace everything rather than guess.
    rowSpans_.assign(size_t(p.height), {0, p.width - 1});
    return;
  }
  rimCos4_ = cos4;
  // Every edge of the rim polygon widens the span of the rows it passes near; 2 px of margin
  // covers the samples' half-pixel reach and the polygon's chords.
  constexpr double kMargin = 2.0;
  for (size_t k = 0; k < rim.size(); ++k) {
    const Vec2<double>& a = rim[k];
    const Vec2<double>& b = rim[(k + 1) % rim.size()];
    const int j0 = std::max(0, int(std::floor(std::min(a.y(), b.y()) - kMargin)));
    const int j1 = std::min(p.height - 1, int(std::ceil(std::max(a.y(), b.y()) + kMargin)));
    const int i0 = std::max(0, int(std::floor(std::min(a.x(), b.x()) - kMargin)));
    const int i1 = std::min(p.width - 1, int(std::ceil(std::max(a.x(), b.x()) + kMargin)));
    for (int j = j0; j <= j1; ++j) {
      auto& s = rowSpans_[size_t(j)];
      if (s.second < s.first)
        s = {i0, i1};
      else
        s = {std::min(s.first, i0), std::max(s.second, i1)};
    }
  }
}

// Per-thread buffers, sized on first use and kept for the thread's later bands.
struct Renderer::Workspace {
  // Cone-frame mirror rays at the pixel corners of a band: (rows + 1) x (columns + 1).
  std::vector<Ray<double>> corner;
  std::vector<std::uint8_t> cornerValid;
  // The samples of the pixel being traced: cone-frame mirror ray and where the albedo goes.
  std::vector<Ray<double>> pending;
  std::vector<int> pendingSlot;
  std::vector<float> samples;  // one row's sample albedos, pixel by pixel
};

namespace {

constexpr int kBandRows = 8;             // rows that share one lattice of corner rays
constexpr double kSmoothCos = 0.999838;  // cos(0.018 rad): see smoothCell()
constexpr float kTMin = 1e-3f;           // mm: the ray leaves the mirror surface

// Sample (a, b) of n x n, as a fraction of its pixel from the pixel's corner (i - 1/2, j - 1/2):
// a grid sheared by 1/n so that all n^2 samples have different columns and different rows
// (n-rooks). A regular grid resolves an edge that runs along the pixel grid to 1/n px only; the
// vertical edges of a face seen head-on do that, and a 4 x 4 grid then moves an X-corner by up
// to 0.3 px. The pattern is point-symmetric about the pixel centre, so it adds no bias.
Vec2<double> sampleOffset(int a, int b, int n) {
  return {(a + (b + 0.5) / n) / n, (b + (a + 0.5) / n) / n};
}

// Whether a pixel's four corner rays (00, 10, 01, 11) are close enough to interpolate: both
// diagonals' directions within 0.018 rad. The ray field's singularity is the apex's image,
// about which the reflected azimuth turns once; diagonal directions differ there by about
// 1.4 / r rad at r px from it, and the bilinear error, measured, is about 6 to 13 times the
// square of that difference in pixels (the larger for a camera off the axis). 0.018 rad keeps
// it under 0.005 px and sends the pixels within about 80 px of the centre to exact sampling.
bool smoothCell(const Ray<double>& c00, const Ray<double>& c10, const Ray<double>& c01,
                const Ray<double>& c11) {
  return c00.dir.dot(c11.dir) > kSmoothCos && c10.dir.dot(c01.dir) > kSmoothCos;
}

// The mirror ray at fraction (fx, fy) of a pixel from its corner 00 (both 0..1).
Ray<double> interpolateCell(const Ray<double>& c00, const Ray<double>& c10, const Ray<double>& c01,
                            const Ray<double>& c11, double fx, double fy) {
  const double w00 = (1 - fx) * (1 - fy);
  const double w10 = fx * (1 - fy);
  const double w01 = (1 - fx) * fy;
  const double w11 = fx * fy;
  return {w00 * c00.origin + w10 * c10.origin + w01 * c01.origin + w11 * c11.origin,
          w00 * c00.dir + w10 * c10.dir + w01 * c01.dir + w11 * c11.dir};
}

void setLane(RayPacket& pk, int k, const Vec3<double>& o, const Vec3<double>& d, float tMax) {
  pk.ox[k] = float(o.x());
  pk.oy[k] = float(o.y());
  pk.oz[k] = float(o.z());
  pk.dx[k] = float(d.x());
  pk.dy[k] = float(d.y());
  pk.dz[k] = float(d.z());
  pk.tMax[k] = tMax;
}

}  // namespace

void Renderer::traceExact(const PoseTransform<double>& pose, Workspace& ws) const {
  for (size_t first = 0; first < ws.pending.size(); first += kPacketSize) {
    RayPacket pk;
    pk.count = int(std::min<size_t>(kPacketSize, ws.pending.size() - first));
    for (int k = 0; k < pk.count; ++k) {
      const Ray<double>& r = ws.pending[first + size_t(k)];
      setLane(pk, k, pose.pointToWorld(r.origin), pose.directionToWorld(r.dir),
              std::numeric_limits<float>::infinity());
    }
    PacketHits hits;
    bvh_->intersect(pk, kTMin, &hits);
    for (int k = 0; k < pk.count; ++k)
      ws.samples[size_t(ws.pendingSlot[first + size_t(k)])] = hits.albedo[k];
  }
}

// The virtual-point model says a pixel shows the points P whose virtual point V (P mirrored in
// the tangent plane at P's own azimuth, SPEC §3 step 4) lies on the pixel's camera ray
// V(s) = c + s d; the mirroring keeps the azimuth, so that set is the curve of the V(s)
// mirrored each at its own azimuth. It is straight only when the camera centre c is on the axis:
// V's azimuth moves with s as about (offset of c) / (distance of V from the axis), which near
// the image centre is tens of milliradians over a metre. Two passes:
//  1. the curve as chords between points at geometrically growing s finds the first thing it
//     meets, and roughly where (to within millimetres);
//  2. for a fixed azimuth theta, the points whose image in the tangent plane at theta lies on
//     the camera ray form a straight ray; the model's hit is the one on that ray whose V has
//     azimuth theta itself. Starting from the chord hit, trace the ray, take V's azimuth at the
//     hit and repeat: the map contracts strongly and settles in two or three rounds.
// A sample whose refinement loses its object (an edge) keeps the chord pass's answer.
void Renderer::traceVirtual(const PoseTransform<double>& pose, Workspace& ws) const {
  constexpr double kSteps[] = {0, 25, 100, 400, 1600, 6400, 25600};  // mm of s beyond the mirror
  constexpr int kPoints = int(std::size(kSteps));
  constexpr int kMaxUpdates = 5;
  constexpr double kConverged = 1e-9;  // rad of azimuth: far below a thousandth of a pixel
  const Vec3<double>& c = model_.camCentre();
  const double sa = model_.sinAlpha();
  const double ca = model_.cosAlpha();
  const auto normalOf = [&](const Vec3<double>& v) {  // tangent plane at v's azimuth
    const double rho = std::hypot(v.x(), v.y());
    return Vec3<double>(ca * v.x() / rho, ca * v.y() / rho, -sa);
  };
  for (size_t first = 0; first < ws.pending.size(); first += kPacketSize) {
    const int count = int(std::min<size_t>(kPacketSize, ws.pending.size() - first));
    double sHit[kPacketSize], s[kPacketSize];
    Vec3<double> d[kPacketSize], chain[kPacketSize][kPoints];
    bool found[kPacketSize] = {}, settled[kPacketSize] = {};
    float albedo[kPacketSize] = {};
    for (int k = 0; k < count; ++k) {
      const Vec3<double>& x = ws.pending[first + size_t(k)].origin;  // V(sHit) = P: on the mirror
      sHit[k] = (x - c).norm();
      d[k] = (x - c) / sHit[k];
      for (int q = 0; q < kPoints; ++q) {
        const Vec3<double> v = c + (sHit[k] + kSteps[q]) * d[k];
        const Vec3<double> n = normalOf(v);
        chain[k][q] = pose.pointToWorld(v - 2 * v.dot(n) * n);
      }
    }
    // 1. Chords.
    for (int q = 0; q + 1 < kPoints; ++q) {
      RayPacket pk;
      int lane[kPacketSize];
      pk.count = 0;
      for (int k = 0; k < count; ++k) {
        if (found[k]) continue;
        lane[pk.count] = k;
        setLane(pk, pk.count++, chain[k][q], chain[k][q + 1] - chain[k][q], 1.0f);
      }
      if (pk.count == 0) break;
      PacketHits hits;
      float t[kPacketSize];
      bvh_->intersect(pk, q == 0 ? 1e-6f : 0.0f, &hits, t);
      for (int l = 0; l < pk.count; ++l) {
        if (!hits.hit[l]) continue;
        const int k = lane[l];
        found[k] = true;
        albedo[k] = hits.albedo[l];
        s[k] = sHit[k] + kSteps[q] + double(t[l]) * (kSteps[q + 1] - kSteps[q]);
      }
    }
    // 2. Fixed-point refinement of the azimuth.
    for (int k = 0; k < count; ++k) settled[k] = !found[k];
    for (int update = 0; update < kMaxUpdates; ++update) {
      RayPacket pk;
      int lane[kPacketSize];
      Vec3<double> normal[kPacketSize];
      pk.count = 0;
      for (int k = 0; k < count; ++k) {
        if (settled[k]) continue;
        const Vec3<double> n = normalOf(c + s[k] * d[k]);
        const Vec3<double> v0 = c + sHit[k] * d[k];
        normal[pk.count] = n;
        lane[pk.count] = k;
        setLane(pk, pk.count++, pose.pointToWorld(v0 - 2 * v0.dot(n) * n),
                pose.directionToWorld(d[k] - 2 * d[k].dot(n) * n),
                std::numeric_limits<float>::infinity());
      }
      if (pk.count == 0) break;
      PacketHits hits;
      float t[kPacketSize];
      bvh_->intersect(pk, kTMin, &hits, t);
      for (int l = 0; l < pk.count; ++l) {
        const int k = lane[l];
        if (!hits.hit[l]) {
          settled[k] = true;  // lost it: an edge; the chord pass's answer stands
          continue;
        }
        albedo[k] = hits.albedo[l];
        s[k] = sHit[k] + double(t[l]);
        const Vec3<double> n = normalOf(c + s[k] * d[k]);
        settled[k] = (n - normal[l]).norm() < kConverged;
      }
    }
    for (int k = 0; k < count; ++k)
      ws.samples[size_t(ws.pendingSlot[first + size_t(k)])] = albedo[k];
  }
}

void Renderer::traceRows(const PoseTransform<double>& pose, const RenderOptions& o, int rowParity,
                         int j0, int j1, Workspace& ws, float* out) const {
  const SensorParams<double>& p = model_.params();
  const int n = o.supersample;

  // The columns to trace in row j: the mirror's span, cut to the window if there is one.
  const auto span = [&](int j) -> std::pair<int, int> {
    auto [i0, i1] = rowSpans_[size_t(j)];
    const PixelWindow& w = o.window;
    if (rowParity >= 0 && (j & 1) != rowParity) return {0, -1};
    if (w.empty()) return {i0, i1};
    if (j < w.j0 || j > w.j1) return {0, -1};
    return {std::max(i0, w.i0), std::min(i1, w.i1)};
  };
  // Corner rays of the band: corner (ci, cj) is the pixel corner (c0 + ci - 1/2, j0 + cj - 1/2).
  int c0 = p.width;
  int c1 = -1;
  for (int j = j0; j < j1; ++j) {
    const auto [i0, i1] = span(j);
    if (i0 <= i1) c0 = std::min(c0, i0), c1 = std::max(c1, i1);
  }
  if (c1 < c0) return;
  const int cols = c1 - c0 + 2;
  const int rows = j1 - j0 + 1;
  const bool interpolate = !o.exactSamples;
  if (interpolate) {
    ws.corner.resize(size_t(cols) * size_t(rows));
    ws.cornerValid.resize(ws.corner.size());
    for (int cj = 0; cj < rows; ++cj)
      for (int ci = 0; ci < cols; ++ci) {
        const size_t k = size_t(cj) * size_t(cols) + size_t(ci);
        ws.cornerValid[k] =
            backProjectCone(model_, Vec2<double>(c0 + ci - 0.5, j0 + cj - 0.5), &ws.corner[k]);
      }
  }

  const int perPixel = n * n;
  // Packets hold the samples of one pixel, or of `group` neighbours when a pixel has fewer
  // samples than a packet has lanes. Groups start at multiples of `group` in the frame, so a
  // pixel is traced in the same company whatever the span or window.
  const int group = std::max(1, kPacketSize / perPixel);
  const auto flush = [&] {
    if (ws.pending.empty()) return;
    if (o.model == ReflectionModel::kVirtualPoint)
      traceVirtual(pose, ws);
    else
      traceExact(pose, ws);
    ws.pending.clear();
    ws.pendingSlot.clear();
  };
  for (int j = j0; j < j1; ++j) {
    const auto [i0, i1] = span(j);
    if (i1 < i0) continue;
    ws.samples.assign(size_t(i1 - i0 + 1) * size_t(perPixel), 0.0f);
    for (int i = i0; i <= i1; ++i) {
      if (i % group == 0) flush();
      const Ray<double>* k00 = nullptr;
      const Ray<double>*k10 = nullptr, *k01 = nullptr, *k11 = nullptr;
      if (interpolate) {
        const size_t at = size_t(j - j0) * size_t(cols) + size_t(i - c0);
        const size_t at01 = at + size_t(cols);
        if (ws.cornerValid[at] && ws.cornerValid[at + 1] && ws.cornerValid[at01] &&
            ws.cornerValid[at01 + 1] &&
            smoothCell(ws.corner[at], ws.corner[at + 1], ws.corner[at01], ws.corner[at01 + 1]))
          k00 = &ws.corner[at], k10 = &ws.corner[at + 1], k01 = &ws.corner[at01],
          k11 = &ws.corner[at01 + 1];
      }
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
          Ray<double> r;
          const Vec2<double> f = sampleOffset(a, b, n);
          if (k00 != nullptr) {
            r = interpolateCell(*k00, *k10, *k01, *k11, f.x(), f.y());
          } else if (!backProjectCone(model_, Vec2<double>(i - 0.5 + f.x(), j - 0.5 + f.y()), &r)) {
            continue;  // the housing: black
          }
          ws.pending.push_back(r);
          ws.pendingSlot.push_back((i - i0) * perPixel + b * n + a);
        }
    }
    flush();
    float* row = out + size_t(j) * size_t(p.width);
    for (int i = i0; i <= i1; ++i) {
      float sum = 0;
      const float* s = ws.samples.data() + size_t(i - i0) * size_t(perPixel);
      for (int k = 0; k < perPixel; ++k) sum += s[k];
      row[i] = 255.0f * sum / float(perPixel);
    }
  }
}

bool Renderer::sampleRay(const Vec2<double>& px, bool exactSamples, Ray<double>* cone) const {
  if (exactSamples) return backProjectCone(model_, px, cone);
  // The pixel holding px, and px's fraction of it from its corner (i - 1/2, j - 1/2).
  const double ci = std::floor(px.x() + 0.5) - 0.5;
  const double cj = std::floor(px.y() + 0.5) - 0.5;
  Ray<double> c[4];
  bool valid = true;
  for (int k = 0; k < 4; ++k)
    valid &= backProjectCone(model_, Vec2<double>(ci + (k & 1), cj + (k >> 1)), &c[k]);
  if (!valid || !smoothCell(c[0], c[1], c[2], c[3])) return backProjectCone(model_, px, cone);
  *cone = interpolateCell(c[0], c[1], c[2], c[3], px.x() - ci, px.y() - cj);
  return true;
}

GreyImage Renderer::traceRowsOf(const Pose<double>& poseIn, const RenderOptions& o,
                                int rowParity) const {
  const SensorParams<double>& p = model_.params();
  const PoseTransform<double> pose(poseIn);
  GreyImage out{p.width, p.height, std::vector<float>(size_t(p.width) * size_t(p.height), 0.0f)};
  // Bands of rows are handed out in order; each is traced the same way whoever takes it.
  const int bands = (p.height + kBandRows - 1) / kBandRows;
  std::atomic<int> nextBand{0};
  const auto work = [&] {
    Workspace ws;
    for (int b; (b = nextBand.fetch_add(1)) < bands;)
      traceRows(pose, o, rowParity, b * kBandRows, std::min(p.height, (b + 1) * kBandRows), ws,
                out.pixels.data());
  };
  const int threads = std::clamp(o.threads, 1, bands);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return out;
}

namespace {

// One pass of a separable Gaussian along rows (dx = 1) or columns (dx = width), edges clamped.
void blurPass(const std::vector<float>& in, std::vector<float>& out, int width, int height,
              const std::vector<float>& kernel, bool alongRows) {
  const int r = int(kernel.size()) / 2;
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      float acc = 0;
      for (int k = -r; k <= r; ++k) {
        const int ii = alongRows ? std::clamp(i + k, 0, width - 1) : i;
        const int jj = alongRows ? j : std::clamp(j + k, 0, height - 1);
        acc += kernel[size_t(k + r)] * in[size_t(jj) * size_t(width) + size_t(ii)];
      }
      out[size_t(j) * size_t(width) + size_t(i)] = acc;
    }
}

}  // namespace

Pose<double> Renderer::poseAt(const Pose<double>& pose, const MotionOptions& m, double tMs) {
  const double t = tMs / 1000;
  Pose<double> out{pose.t + t * m.velocity, pose.r};
  const Vec3<double> turn = t * m.angularVelocity;
  const double angle = turn.norm();
  if (angle > 0) {
    const Mat3<double> r = Eigen::AngleAxisd(angle, turn / angle).toRotationMatrix() *
                           rotationXYZ(pose.r.x(), pose.r.y(), pose.r.z());
    out.r = anglesXYZ(r);
  }
  return out;
}

void Renderer::exposeRows(const Pose<double>& pose, const RenderOptions& o, double tcMs,
                          int rowParity, GreyImage& out) const {
  const MotionOptions& m = o.motion;
  const int n = m.exposureMs > 0 ? m.subposes : 1;
  for (int k = 0; k < n; ++k) {
    const double t = tcMs + m.exposureMs * ((k + 0.5) / n - 0.5);
    const GreyImage sub = traceRowsOf(poseAt(pose, m, t), o, rowParity);
    for (size_t q = 0; q < out.pixels.size(); ++q) out.pixels[q] += sub.pixels[q] / float(n);
  }
}

GreyImage Renderer::expose(const Pose<double>& pose, const RenderOptions& o) const {
  const MotionOptions& m = o.motion;
  // A still sensor sees the same image at every instant, whatever the exposure or fields.
  if (!m.moving() || (!m.interlaced && (m.exposureMs == 0 || m.subposes == 1)))
    return trace(pose, o);
  const SensorParams<double>& p = model_.params();
  GreyImage out{p.width, p.height, std::vector<float>(size_t(p.width) * size_t(p.height), 0.0f)};
  if (!m.interlaced) {
    exposeRows(pose, o, 0, -1, out);
  } else {
    exposeRows(pose, o, -m.fieldPeriodMs / 2, 0, out);
    exposeRows(pose, o, m.fieldPeriodMs / 2, 1, out);
  }
  return out;
}

Image Renderer::finish(const GreyImage& grey, const RenderOptions& o) const {
  const int w = grey.width;
  const int h = grey.height;
  GreyImage v = grey;

  if (o.blurSigma > 0) {
    const int r = std::max(1, int(std::ceil(3 * o.blurSigma)));
    std::vector<float> kernel(size_t(2 * r + 1));
    double sum = 0;
    for (int k = -r; k <= r; ++k)
      sum += kernel[size_t(k + r)] = float(std::exp(-0.5 * k * k / (o.blurSigma * o.blurSigma)));
    for (float& k : kernel) k = float(k / sum);
    std::vector<float> tmp(v.pixels.size());
    blurPass(v.pixels, tmp, w, h, kernel, true);
    blurPass(tmp, v.pixels, w, h, kernel, false);
  }

  // Natural vignetting: irradiance falls as cos^4 of the chief ray's angle to the axis; a lens
  // that vignettes more is modelled as that fall-off scaled (share > 1), clipped at 0.
  double share = o.vignetting;
  if (o.vignettingRim < 1 && rimCos4_ < 1) share = (1 - o.vignettingRim) / (1 - rimCos4_);
  if (share > 0) {
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        Vec3<double> ray;
        if (!unprojectPinhole(model_.params(), Vec2<double>(i, j), &ray)) continue;
        const double cos2 = 1.0 / ray.squaredNorm();
        const double gain = std::max(0.0, 1 - share * (1 - cos2 * cos2));
        v.pixels[size_t(j) * size_t(w) + size_t(i)] *= float(gain);
      }
  }
  return applySensorResponse(v, o);
}

}  // namespace syclop
