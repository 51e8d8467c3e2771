// X-corner extraction: smoothing, saddle strength, non-maximum suppression, ring test, sub-pixel
// saddle fit. All buffers are sized in the constructor.
#include "syclop/algo/landmark_extractor.hpp"

#include <algorithm>
#include <cmath>

#include "syclop/algo/camera.hpp"
#include "syclop/algo/exact_model.hpp"

namespace syclop {

namespace {

constexpr int kPad = 4;  // smoothing (2) + derivative (1) + one spare, px

bool weaker(const ImagePoint& a, const ImagePoint& b) {
  return a.strength > b.strength;
}

// The filters run in integers so that they vectorise: the binomial [1 4 6 4 1] smoothing keeps
// 16 x grey (<= 4080, uint16) after each pass (the second pass divides its sum by 16, rounded);
// the saddle strength (4 Ixy)^2 - 16 Ixx Iyy = 16 (Ixy^2 - Ixx Iyy) on that scale stays within
// int32. Hence one unit of response is 1 / (16 * 16 * 16) grey^2.
constexpr float kSmoothToGrey = 1.0f / 16;
constexpr float kResponseScale = 16.0f * 16.0f * 16.0f;

#if defined(__x86_64__)
#define SYCLOP_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SYCLOP_VECTOR_CLONES
#endif

SYCLOP_VECTOR_CLONES
void smoothRow(const std::uint8_t* __restrict in, std::uint16_t* __restrict out, int x0, int x1) {
  for (int i = x0; i < x1; ++i)
    out[i] = std::uint16_t(in[i - 2] + in[i + 2] + 4 * (in[i - 1] + in[i + 1]) + 6 * in[i]);
}

// `in` points at row j - 2 of the row-smoothed image; writes row j.
SYCLOP_VECTOR_CLONES
void smoothColumns(const std::uint16_t* __restrict in, int stride, std::uint16_t* __restrict out,
                   int x0, int x1) {
  const std::uint16_t* a = in;
  const std::uint16_t* b = a + stride;
  const std::uint16_t* c = b + stride;
  const std::uint16_t* d = c + stride;
  const std::uint16_t* e = d + stride;
  for (int i = x0; i < x1; ++i)
    out[i] = std::uint16_t((a[i] + e[i] + 4 * (b[i] + d[i]) + 6 * c[i] + 8) >> 4);
}

SYCLOP_VECTOR_CLONES
void saddleRow(const std::uint16_t* __restrict p, int stride, std::int32_t* __restrict out, int x0,
               int x1) {
  const std::uint16_t* up = p - stride;
  const std::uint16_t* dn = p + stride;
  for (int i = x0; i < x1; ++i) {
    const std::int32_t ixx = p[i + 1] - 2 * p[i] + p[i - 1];
    const std::int32_t iyy = up[i] - 2 * p[i] + dn[i];
    const std::int32_t ixy4 = dn[i + 1] - dn[i - 1] - up[i + 1] + up[i - 1];
    out[i] = ixy4 * ixy4 - 16 * ixx * iyy;
  }
}

}  // namespace

LandmarkExtractor::LandmarkExtractor(const SensorModel<double>& sensor,
                                     const ExtractorConfig& config)
    : config_(config), width_(sensor.params().width), height_(sensor.params().height) {
  // The mirror disc: pixels whose ray meets the mirror, eroded by the rim margin, minus a small
  // disc about the apex image.
  std::vector<std::uint8_t> disc(size_t(width_) * height_, 0);
  for (int j = 0; j < height_; ++j)
    for (int i = 0; i < width_; ++i) {
      Ray<double> ray;
      disc[size_t(j) * width_ + i] = backProjectCone(sensor, Vec2<double>(i, j), &ray);
    }
  Vec2<double> apex;
  projectPinhole(sensor.params(), sensor.params().ct, &apex);
  const int m = std::max(config.rimMargin, 1);
  const auto inDisc = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < width_ && j < height_ && disc[size_t(j) * width_ + i];
  };
  const int border = kPad + int(std::ceil(config.ringRadius)) + 3;
  spans_.assign(height_, Span{0, 0});
  boxX0_ = width_, boxY0_ = height_, boxX1_ = 0, boxY1_ = 0;
  for (int j = border; j < height_ - border; ++j) {
    Span s{0, 0};
    for (int i = border; i < width_ - border; ++i) {
      const int d = int(m * 0.7071);
      const bool keep = inDisc(i, j) && inDisc(i - m, j) && inDisc(i + m, j) && inDisc(i, j - m) &&
                        inDisc(i, j + m) && inDisc(i - d, j - d) && inDisc(i + d, j - d) &&
                        inDisc(i - d, j + d) && inDisc(i + d, j + d);
      if (!keep) continue;
      if (s.end <= s.begin) s.begin = i;
      s.end = i + 1;  // the disc is convex per row: one span
    }
    if (s.end > s.begin) {
      spans_[j] = s;
      boxX0_ = std::min(boxX0_, s.begin - kPad), boxX1_ = std::max(boxX1_, s.end + kPad);
      boxY0_ = std::min(boxY0_, j - kPad), boxY1_ = std::max(boxY1_, j + 1 + kPad);
    }
  }
  // The apex's neighbourhood is cut out of the spans as a separate test in extract(); keep the
  // apex for that.
  apexU_ = float(apex.x()), apexV_ = float(apex.y());
  rowBlur_.assign(size_t(width_) * height_, 0);
  smooth_.assign(size_t(width_) * height_, 0);
  response_.assign(size_t(width_) * height_, 0);
  candidates_.reserve(size_t(config.maxCandidates));
  for (int k = 0; k < kRingSamples; ++k) {
    const float a = float(k) * (2.0f * kPi<float> / kRingSamples);
    ring_[k] = {config.ringRadius * std::cos(a), config.ringRadius * std::sin(a), 0};
  }
}

float LandmarkExtractor::smoothedAt(float u, float v) const {
  const int i = int(std::floor(u)), j = int(std::floor(v));
  const float fu = u - float(i), fv = v - float(j);
  const std::uint16_t* p = &smooth_[size_t(j) * width_ + i];
  return kSmoothToGrey * ((1 - fv) * ((1 - fu) * float(p[0]) + fu * float(p[1])) +
                          fv * ((1 - fu) * float(p[width_]) + fu * float(p[width_ + 1])));
}

// Catmull-Rom bicubic value of the smoothed image and its gradient; bilinear interpolation
// would bias the symmetry fit of refine() by up to ~0.05 px on sharp corners.
float LandmarkExtractor::cubicAt(float u, float v, float* du, float* dv) const {
  const int i = int(std::floor(u)), j = int(std::floor(v));
  const float tu = u - float(i), tv = v - float(j);
  const auto weights = [](float t, float* w, float* dw) {
    const float t2 = t * t, t3 = t2 * t;
    w[0] = 0.5f * (-t3 + 2 * t2 - t), w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5f * (-3 * t3 + 4 * t2 + t), w[3] = 0.5f * (t3 - t2);
    dw[0] = 0.5f * (-3 * t2 + 4 * t - 1), dw[1] = 0.5f * (9 * t2 - 10 * t);
    dw[2] = 0.5f * (-9 * t2 + 8 * t + 1), dw[3] = 0.5f * (3 * t2 - 2 * t);
  };
  float wu[4], dwu[4], wv[4], dwv[4];
  weights(tu, wu, dwu);
  weights(tv, wv, dwv);
  float val = 0, gu = 0, gv = 0;
  for (int b = 0; b < 4; ++b) {
    const std::uint16_t* q = &smooth_[size_t(j - 1 + b) * width_ + (i - 1)];
    const float p[4] = {float(q[0]), float(q[1]), float(q[2]), float(q[3])};
    const float row = wu[0] * p[0] + wu[1] * p[1] + wu[2] * p[2] + wu[3] * p[3];
    const float drow = dwu[0] * p[0] + dwu[1] * p[1] + dwu[2] * p[2] + dwu[3] * p[3];
    val += wv[b] * row, gu += wv[b] * drow, gv += dwv[b] * row;
  }
  *du = kSmoothToGrey * gu, *dv = kSmoothToGrey * gv;
  return kSmoothToGrey * val;
}

// Four alternating sectors around the point, point-symmetric, with enough contrast.
bool LandmarkExtractor::quickSymmetryTest(int i, int j) const {
  // Point symmetry on 8 grid neighbours at distance ~ringRadius: at an X-corner opposite samples
  // agree; on the flank of a blob or an edge they differ by the contrast. No interpolation.
  const int r = int(std::lround(config_.ringRadius)),
            d = int(std::lround(config_.ringRadius * 0.7071f));
  const std::uint16_t* p = &smooth_[size_t(j) * width_ + i];
  const int w = width_;
  const int a[4][2] = {{p[r], p[-r]},
                       {p[r * w], p[-r * w]},
                       {p[d * w + d], p[-d * w - d]},
                       {p[d * w - d], p[-d * w + d]}};
  int lo = 1 << 30, hi = -1, asym = 0;
  for (const auto& pair : a) {
    lo = std::min({lo, pair[0], pair[1]}), hi = std::max({hi, pair[0], pair[1]});
    asym += std::abs(pair[0] - pair[1]);
  }
  const int range = hi - lo;
  return float(range) * kSmoothToGrey >= config_.minContrast && asym <= 2 * range;
}

bool LandmarkExtractor::sectorTest(float u, float v) const {
  float s[kRingSamples];
  float lo = 1e9f, hi = -1e9f, mean = 0;
  for (int k = 0; k < kRingSamples; ++k) {
    s[k] = smoothedAt(u + ring_[k].u, v + ring_[k].v);
    lo = std::min(lo, s[k]), hi = std::max(hi, s[k]), mean += s[k];
  }
  mean /= kRingSamples;
  const float range = hi - lo;
  if (range < config_.minContrast) return false;
  float asym = 0;
  for (int k = 0; k < kRingSamples / 2; ++k) asym += std::abs(s[k] - s[k + kRingSamples / 2]);
  if (asym / (kRingSamples / 2) > 0.35f * range) return false;
  // At an X-corner the centre is mid-grey; on a dark or bright band (which also shows four
  // point-symmetric sectors) it is not.
  if (std::abs(smoothedAt(u, v) - mean) > 0.2f * range) return false;
  // Sign changes about the mean, with a dead band so noise at a sector boundary counts once.
  int changes = 0, last = 0, first = 0;
  const float band = 0.15f * range;
  for (int k = 0; k < kRingSamples; ++k) {
    const int sign = s[k] > mean + band ? 1 : (s[k] < mean - band ? -1 : 0);
    if (sign == 0) continue;
    if (first == 0) first = sign;
    if (last != 0 && sign != last) ++changes;
    last = sign;
  }
  if (last != 0 && first != 0 && last != first) ++changes;
  return changes == 4;
}

// Sub-pixel X-corner position q. Two edge lines crossing at q, blurred by any symmetric kernel
// and seen through any locally affine warp, give an image that is point-symmetric about q:
// S(q + d) = S(q - d). Gauss-Newton on r_d(q) = S(q + d) - S(q - d) over a window of offsets d
// (each pair once, Gaussian weights) finds that centre whatever the crossing angle.
bool LandmarkExtractor::refine(float* u, float* v) const {
  constexpr int kHalf = 5;
  constexpr float kInvTwoSigma2 = 1.0f / (2.0f * 3.0f * 3.0f);
  const float u0 = *u, v0 = *v;
  float qu = u0, qv = v0;
  for (int it = 0; it < 8; ++it) {
    float a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
    for (int dy = 0; dy <= kHalf; ++dy)
      for (int dx = -kHalf; dx <= kHalf; ++dx) {
        if (dy == 0 && dx <= 0) continue;
        const float w = std::exp(-float(dx * dx + dy * dy) * kInvTwoSigma2);
        float gpu, gpv, gmu, gmv;
        const float r = cubicAt(qu + float(dx), qv + float(dy), &gpu, &gpv) -
                        cubicAt(qu - float(dx), qv - float(dy), &gmu, &gmv);
        const float ju = gpu - gmu, jv = gpv - gmv;
        a11 += w * ju * ju, a12 += w * ju * jv, a22 += w * jv * jv;
        b1 += w * ju * r, b2 += w * jv * r;
      }
    const float det = a11 * a22 - a12 * a12;
    if (!(det > 1e-6f * (a11 + a22) * (a11 + a22))) return false;
    float su = -(a22 * b1 - a12 * b2) / det, sv = -(a11 * b2 - a12 * b1) / det;
    const float n = std::abs(su) + std::abs(sv);
    if (n > 1.0f) su /= n, sv /= n;  // at most one pixel per step
    qu += su, qv += sv;
    if (std::abs(qu - u0) > 2.5f || std::abs(qv - v0) > 2.5f) return false;
    if (n < 1e-3f) break;
  }
  *u = qu, *v = qv;
  return true;
}

int LandmarkExtractor::extract(const ImageView& frame, std::span<ImagePoint> out) {
  if (frame.width != width_ || frame.height != height_ || frame.data == nullptr) return -1;
  for (int j = boxY0_ - 2; j < boxY1_ + 2; ++j)
    smoothRow(frame.row(j), &rowBlur_[size_t(j) * width_], boxX0_, boxX1_);
  for (int j = boxY0_; j < boxY1_; ++j)
    smoothColumns(&rowBlur_[size_t(j - 2) * width_], width_, &smooth_[size_t(j) * width_], boxX0_,
                  boxX1_);
  for (int j = 0; j < height_; ++j) {
    const Span s = spans_[j];
    if (s.end > s.begin)
      saddleRow(&smooth_[size_t(j) * width_], width_, &response_[size_t(j) * width_], s.begin,
                s.end);
  }
  // Local maxima above the threshold, the strongest maxCandidates kept in a min-heap.
  candidates_.clear();
  const float r2Inner = float(config_.innerRadius * config_.innerRadius);
  const std::int32_t threshold = std::int32_t(std::min(config_.minStrength * kResponseScale, 2e9f));
  for (int j = 0; j < height_; ++j) {
    const Span s = spans_[j];
    const std::int32_t* o = &response_[size_t(j) * width_];
    for (int i = s.begin; i < s.end; ++i) {
      const std::int32_t r = o[i];
      if (r <= threshold) continue;
      // Ties go to the first pixel in raster order.
      if (!(r > o[i - 1] && r >= o[i + 1] && r > o[i - width_ - 1] && r > o[i - width_] &&
            r > o[i - width_ + 1] && r >= o[i + width_ - 1] && r >= o[i + width_] &&
            r >= o[i + width_ + 1]))
        continue;
      const float du = float(i) - apexU_, dv = float(j) - apexV_;
      if (du * du + dv * dv < r2Inner) continue;
      const ImagePoint c{float(i), float(j), float(r) / kResponseScale};
      if (int(candidates_.size()) < config_.maxCandidates) {
        candidates_.push_back(c);
        std::push_heap(candidates_.begin(), candidates_.end(), weaker);
      } else if (c.strength > candidates_.front().strength) {
        std::pop_heap(candidates_.begin(), candidates_.end(), weaker);
        candidates_.back() = c;
        std::push_heap(candidates_.begin(), candidates_.end(), weaker);
      }
    }
  }
  std::sort(candidates_.begin(), candidates_.end(), weaker);  // strongest first

  int n = 0;
  for (const ImagePoint& c : candidates_) {
    if (n == int(out.size())) break;
    float u = c.u, v = c.v;
    // The cheap ring test first: most maxima (noise, edges, blobs) stop there.
    if (!quickSymmetryTest(int(c.u), int(c.v)) || !sectorTest(u, v) || !refine(&u, &v) ||
        !sectorTest(u, v))
      continue;
    bool duplicate = false;  // two maxima of one saddle refine to the same point
    for (int k = 0; k < n && !duplicate; ++k)
      duplicate = std::abs(out[k].u - u) < 1.5f && std::abs(out[k].v - v) < 1.5f;
    if (!duplicate) out[n++] = ImagePoint{u, v, c.strength};
  }
  return n;
}

}  // namespace syclop
