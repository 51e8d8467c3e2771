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
#define SYCLOP_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define SYCLOP_VECTOR_CLONES
#endif

SYCLOP_VECTOR_CLONES
void smoothRow(const std::uint8_t* __restrict in, std::uint16_t* __restrict out, int x0, int x1) {
  for (int i = x0; i < x1; ++i)
    out[i] = std::uint16_t(in[i - 2] + in[i + 2] + 4 * (in[i - 1] + in[i + 1]) + 6 * in[i]);
}

// rows[0..4]: rows j - 2 .. j + 2 of the row-smoothed image; writes row j.
SYCLOP_VECTOR_CLONES
void smoothColumns(const std::uint16_t* const* rows, std::uint16_t* __restrict out, int x0,
                   int x1) {
  const std::uint16_t* __restrict a = rows[0];
  const std::uint16_t* __restrict b = rows[1];
  const std::uint16_t* __restrict c = rows[2];
  const std::uint16_t* __restrict d = rows[3];
  const std::uint16_t* __restrict e = rows[4];
  // The rows hold at most 16 x 255 = 4080, so the sum (<= 65288) is exact in 16 bits: keeping
  // it there before the shift lets the loop run in 16-bit lanes instead of 32-bit ones.
  for (int i = x0; i < x1; ++i) {
    const std::uint16_t sum = std::uint16_t(a[i] + e[i] + 4 * (b[i] + d[i]) + 6 * c[i] + 8);
    out[i] = std::uint16_t(sum >> 4);
  }
}

SYCLOP_VECTOR_CLONES
void saddleRow(const std::uint16_t* __restrict p, int stride, std::int32_t* __restrict out, int x0,
               int x1) {
  const std::uint16_t* up = p - stride;
  const std::uint16_t* dn = p + stride;
  // In int16 lanes: |4 Ixx|, |4 Iyy| <= 4 * 2 * 4080 = 32640 and |4 Ixy| <= 2 * 4080 fit; only the
  // products need 32 bits.
  for (int i = x0; i < x1; ++i) {
    const std::int16_t ixx4 = std::int16_t(4 * (p[i + 1] - 2 * p[i] + p[i - 1]));
    const std::int16_t iyy4 = std::int16_t(4 * (up[i] - 2 * p[i] + dn[i]));
    const std::int16_t ixy4 = std::int16_t(dn[i + 1] - dn[i - 1] - up[i + 1] + up[i - 1]);
    out[i] = std::int32_t(ixy4) * ixy4 - std::int32_t(ixx4) * iyy4;
  }
}

// out[b] = the largest response of row `o` in columns [x0 + 16 b, x0 + 16 b + 16) (to x1):
// few blocks hold anything above the threshold, and only those are searched for maxima.
constexpr int kBlock = 16;
SYCLOP_VECTOR_CLONES
void blockMaxima(const std::int32_t* __restrict o, int x0, int x1, std::int32_t* __restrict out) {
  int b = 0, i0 = x0;
  for (; i0 + kBlock <= x1; ++b, i0 += kBlock) {
    std::int32_t m = o[i0];
    for (int k = 1; k < kBlock; ++k) m = std::max(m, o[i0 + k]);
    out[b] = m;
  }
  if (i0 < x1) out[b] = *std::max_element(o + i0, o + x1);
}

// Catmull-Rom weights of the 4 samples about t in [0, 1) and of the derivative; bilinear
// interpolation would bias the symmetry fit of refine() by up to ~0.05 px on sharp corners.
void catmullRom(float t, float* w, float* dw) {
  const float t2 = t * t, t3 = t2 * t;
  w[0] = 0.5f * (-t3 + 2 * t2 - t), w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5f * (-3 * t3 + 4 * t2 + t), w[3] = 0.5f * (t3 - t2);
  dw[0] = 0.5f * (-3 * t2 + 4 * t - 1), dw[1] = 0.5f * (9 * t2 - 10 * t);
  dw[2] = 0.5f * (-9 * t2 + 8 * t + 1), dw[3] = 0.5f * (3 * t2 - 2 * t);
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
  // The response of row j is needed where the maximum test of rows j - 1 .. j + 1 reads it.
  responseSpans_.assign(height_, Span{0, 0});
  for (int j = 1; j + 1 < height_; ++j) {
    Span r{width_, 0};
    for (int k = j - 1; k <= j + 1; ++k)
      if (spans_[k].end > spans_[k].begin)
        r.begin = std::min(r.begin, spans_[k].begin - 1),
        r.end = std::max(r.end, spans_[k].end + 1);
    if (r.end > r.begin) responseSpans_[j] = r;
  }
  // The rows stream through small rings: the quick ring test of row j reads the smoothed image
  // down to row j + lag_, and the maximum test the responses of rows j - 1 .. j + 1.
  lag_ = std::max(2, int(std::lround(config.ringRadius)));
  rowBlur_.assign(size_t(width_) * kBlurRows, 0);
  smooth_.assign(size_t(width_) * height_, 0);
  response_.assign(size_t(width_) * (lag_ + 2), 0);
  blockMax_.assign(size_t(width_ / kBlock + 1), 0);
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
// S(q + d) = S(q - d). Gauss-Newton on r_d(q) = S(q + d) - S(q - d) over a window of integer
// offsets d (each pair once, Gaussian weights) finds that centre whatever the crossing angle.
// All samples q + d share q's fractional part, hence their Catmull-Rom weights: per iteration
// the smoothed image is interpolated along the rows once, then down the columns.
bool LandmarkExtractor::refine(float* u, float* v) const {
  constexpr int kHalf = 5, kSide = 2 * kHalf + 1, kRows = kSide + 3;
  static const auto kWeight = [] {
    std::array<std::array<float, kSide>, kHalf + 1> w{};
    for (int dy = 0; dy <= kHalf; ++dy)
      for (int dx = -kHalf; dx <= kHalf; ++dx)
        w[dy][dx + kHalf] = std::exp(-float(dx * dx + dy * dy) / (2.0f * 3.0f * 3.0f));
    return w;
  }();
  const float u0 = *u, v0 = *v;
  float qu = u0, qv = v0;
  for (int it = 0; it < 8; ++it) {
    const int i = int(std::floor(qu)), j = int(std::floor(qv));
    float wu[4], dwu[4], wv[4], dwv[4];
    catmullRom(qu - float(i), wu, dwu);
    catmullRom(qv - float(j), wv, dwv);
    // Along the rows j - kHalf - 1 .. j + kHalf + 2: value and u-derivative at i + dx + fu.
    float row[kRows][kSide], rowDu[kRows][kSide];
    for (int r = 0; r < kRows; ++r) {
      const std::uint16_t* p = &smooth_[size_t(j - kHalf - 1 + r) * width_ + (i - kHalf - 1)];
      for (int c = 0; c < kSide; ++c) {
        const float a = p[c], b = p[c + 1], d = p[c + 2], e = p[c + 3];
        row[r][c] = wu[0] * a + wu[1] * b + wu[2] * d + wu[3] * e;
        rowDu[r][c] = dwu[0] * a + dwu[1] * b + dwu[2] * d + dwu[3] * e;
      }
    }
    // Down the columns: S, dS/du, dS/dv at q + (dx, dy), index [dy + kHalf][dx + kHalf].
    float val[kSide][kSide], gu[kSide][kSide], gv[kSide][kSide];
    for (int y = 0; y < kSide; ++y)
      for (int c = 0; c < kSide; ++c) {
        float s0 = 0, s1 = 0, s2 = 0;
        for (int k = 0; k < 4; ++k) {
          s0 += wv[k] * row[y + k][c], s1 += wv[k] * rowDu[y + k][c], s2 += dwv[k] * row[y + k][c];
        }
        val[y][c] = s0, gu[y][c] = s1, gv[y][c] = s2;
      }
    float a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
    for (int dy = 0; dy <= kHalf; ++dy)
      for (int dx = -kHalf; dx <= kHalf; ++dx) {
        if (dy == 0 && dx <= 0) continue;
        const int py = kHalf + dy, px = kHalf + dx, my = kHalf - dy, mx = kHalf - dx;
        const float w = kWeight[dy][dx + kHalf];
        const float r = val[py][px] - val[my][mx];
        const float ju = gu[py][px] - gu[my][mx], jv = gv[py][px] - gv[my][mx];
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

// Local maxima of row j above the threshold that pass the cheap ring test (most maxima on edges,
// blobs and the mirror's rim stop there), the strongest maxCandidates kept in a min-heap.
void LandmarkExtractor::findCandidates(int j) {
  const Span s = spans_[j];
  const std::int32_t* o = responseRow(j);
  const std::int32_t* up = responseRow(j - 1);
  const std::int32_t* dn = responseRow(j + 1);
  const std::int32_t threshold = std::int32_t(std::min(config_.minStrength * kResponseScale, 2e9f));
  const float r2Inner = float(config_.innerRadius * config_.innerRadius);
  blockMaxima(o, s.begin, s.end, blockMax_.data());
  for (int b = 0, i0 = s.begin; i0 < s.end; ++b, i0 += kBlock) {
    if (blockMax_[b] <= threshold) continue;
    for (int i = i0; i < std::min(i0 + kBlock, s.end); ++i) {
      const std::int32_t r = o[i];
      // Ties go to the first pixel in raster order.
      if (!(r > threshold && r > o[i - 1] && r >= o[i + 1] && r > up[i - 1] && r > up[i] &&
            r > up[i + 1] && r >= dn[i - 1] && r >= dn[i] && r >= dn[i + 1]))
        continue;
      const float du = float(i) - apexU_, dv = float(j) - apexV_;
      if (du * du + dv * dv < r2Inner || !quickSymmetryTest(i, j)) continue;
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
}

int LandmarkExtractor::extract(const ImageView& frame, std::span<ImagePoint> out) {
  if (frame.width != width_ || frame.height != height_ || frame.data == nullptr) return -1;
  // One pass down the rows, each stage as soon as its input rows are there, so that the rows
  // in flight stay in cache: smoothing along row y, then down the columns for row y - 2, the
  // saddle strength of row y - 3, the maxima of row y - 2 - lag_.
  candidates_.clear();
  const auto blurRow = [&](int y) { return &rowBlur_[size_t(y % kBlurRows) * width_]; };
  int nextMaxima = boxY0_;
  for (int y = boxY0_ - 2; y < boxY1_ + 2; ++y) {
    smoothRow(frame.row(y), blurRow(y), boxX0_, boxX1_);
    const int js = y - 2;
    if (js < boxY0_) continue;
    const std::uint16_t* rows[5] = {blurRow(js - 2), blurRow(js - 1), blurRow(js), blurRow(js + 1),
                                    blurRow(js + 2)};
    smoothColumns(rows, &smooth_[size_t(js) * width_], boxX0_, boxX1_);
    const int jr = js - 1;
    const Span rs = responseSpans_[jr];
    if (jr > boxY0_ && rs.end > rs.begin)
      saddleRow(&smooth_[size_t(jr) * width_], width_, responseRow(jr), rs.begin, rs.end);
    for (; nextMaxima <= js - lag_; ++nextMaxima)
      if (spans_[nextMaxima].end > spans_[nextMaxima].begin) findCandidates(nextMaxima);
  }
  for (; nextMaxima < boxY1_; ++nextMaxima)
    if (spans_[nextMaxima].end > spans_[nextMaxima].begin) findCandidates(nextMaxima);
  std::sort(candidates_.begin(), candidates_.end(), weaker);  // strongest first

  int n = 0;
  for (const ImagePoint& c : candidates_) {
    if (n == int(out.size())) break;
    float u = c.u, v = c.v;
    if (!sectorTest(u, v) || !refine(&u, &v) || !sectorTest(u, v)) continue;
    bool duplicate = false;  // two maxima of one saddle refine to the same point
    for (int k = 0; k < n && !duplicate; ++k)
      duplicate = std::abs(out[k].u - u) < 1.5f && std::abs(out[k].v - v) < 1.5f;
    if (!duplicate) out[n++] = ImagePoint{u, v, c.strength};
  }
  return n;
}

}  // namespace syclop
