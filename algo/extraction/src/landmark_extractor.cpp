// X-corner extraction: candidates from the saddle strength of a half-resolution copy of the disc
// (2 x 2 sums, smoothing, saddle strength, non-maximum suppression, quick ring test), then for
// each candidate the full-resolution frame smoothed around it, a sub-pixel saddle fit and the
// sector test. The thresholds follow the frame's noise, estimated first, and each point's own
// contrast. All buffers are sized in the constructor.
#include "syclop/algo/extraction/landmark_extractor.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

// Orders the strongest first: std::sort with it gives strongest-first, and the heap of the
// candidates has its weakest on top (the one to drop when a stronger comes).
bool strongerFirst(const ImagePoint& a, const ImagePoint& b) {
  return a.strength > b.strength;
}

// The filters run in integers so that they vectorise. At full resolution the binomial
// [1 4 6 4 1] smoothing keeps 16 x grey (<= 4080, uint16) after each pass (the second pass
// divides its sum by 16, rounded). At half resolution a 2 x 2 sum is 4 x grey, [1 2 1] along the
// row makes it 16 x grey, and [1 2 1] down the columns divided by 4 keeps 16 x grey. On that
// scale the saddle strength (4 Ixy)^2 - 16 Ixx Iyy = 16 (Ixy^2 - Ixx Iyy) stays within int32, so
// one unit of response is 1 / (16 * 16 * 16) grey^2 per pixel^4 of its grid.
constexpr float kSmoothToGrey = 1.0f / 16;
constexpr float kResponseScale = 16.0f * 16.0f * 16.0f;
// A half pixel's second derivatives are 4 times a pixel's, so its -det H is 16 times larger;
// kHalfScale brings it to full-resolution units. The half grid smooths more (sigma 1.5 px against
// 1 px) and may sample a saddle 1 px off its peak, so a corner's half-resolution strength is a
// fraction of its full-resolution one: 0.15 to 0.27 on the recorded frames, down to 0.10 on the
// narrowest sharp corners of the extraction tests. A candidate needs a tenth of the frame's
// strength floor; the full-resolution maximum it leads to needs the floor itself.
constexpr float kHalfScale = 16.0f;
constexpr float kCandidateStrength = 0.1f;
// The quick ring test on the smoother half image sees a little less contrast.
constexpr float kCandidateContrast = 0.75f;
// A candidate's half-resolution strength against its quick ring's range squared, as a fraction
// of minRelativeStrength: the half image sees 0.1 to 0.27 of the strength and a little less
// range. 0.36 (of 0.01) keeps every corner of the extraction tests; 0.45 of 0.01 lost one.
constexpr float kCandidateShape = 0.36f;
// A candidate's full-resolution saddle maximum is searched within kClimb px of it: the patch
// smoothed for that reaches one more pixel for the neighbours and one for the derivatives.
constexpr int kClimb = 3;
constexpr int kPatchReach = kClimb + 2;
// i - 5 .. i + 10: one vector
constexpr int kPatchW = 16;
constexpr int kPatchH = 2 * kPatchReach + 1;
// Full-resolution pixels about a saddle maximum i that the tests and the fit read: refine()
// reads from 6 px before to 7 px after floor(q), q within 2.5 px of the start, so i - 9 .. i + 9;
// the rings (up to kMaxRingRadius, interpolated) about the maximum and the fitted point stay
// within that. One pixel spare.
constexpr int kReach = 10;
// i - 16 .. i + 15: whole vectors
constexpr int kWindowW = 32;
constexpr int kWindowH = 2 * kReach + 1;
constexpr int kWindowLeft = kWindowW / 2;
// The fitted point moves up to 2.5 px from its maximum, and its ring is interpolated.
constexpr int kMaxRingRadius = kReach - 4;
// The noise is sampled in blocks of kNoiseBlock x kNoiseBlock px every kNoiseStep px (about 130).
constexpr int kNoiseBlock = 8;
constexpr int kNoiseStep = 40;

#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)  // ThreadSanitizer cannot run ifuncs
#define SYCLOP_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define SYCLOP_VECTOR_CLONES
#endif

// out[i] = the sum of the 2 x 2 pixels (2i .. 2i + 1) of rows a and b.
SYCLOP_VECTOR_CLONES
void halfSumRow(const std::uint8_t* __restrict a, const std::uint8_t* __restrict b,
                std::uint16_t* __restrict out, int x0, int x1) {
  for (int i = x0; i < x1; ++i)
    out[i] = std::uint16_t(a[2 * i] + a[2 * i + 1] + b[2 * i] + b[2 * i + 1]);
}

SYCLOP_VECTOR_CLONES
void smoothHalfRow(const std::uint16_t* __restrict in, std::uint16_t* __restrict out, int x0,
                   int x1) {
  for (int i = x0; i < x1; ++i) out[i] = std::uint16_t(in[i - 1] + 2 * in[i] + in[i + 1]);
}

SYCLOP_VECTOR_CLONES
void smoothHalfColumns(const std::uint16_t* __restrict a, const std::uint16_t* __restrict b,
                       const std::uint16_t* __restrict c, std::uint16_t* __restrict out, int x0,
                       int x1) {
  // The sum (<= 4 * 4080 + 2) is exact in 16 bits: the loop runs in 16-bit lanes.
  for (int i = x0; i < x1; ++i) {
    const std::uint16_t sum = std::uint16_t(a[i] + 2 * b[i] + c[i] + 2);
    out[i] = std::uint16_t(sum >> 2);
  }
}

inline void smoothRow(const std::uint8_t* __restrict in, std::uint16_t* __restrict out, int x0,
                      int x1) {
  for (int i = x0; i < x1; ++i)
    out[i] = std::uint16_t(in[i - 2] + in[i + 2] + 4 * (in[i - 1] + in[i + 1]) + 6 * in[i]);
}

// rows[0..4]: rows j - 2 .. j + 2 of the row-smoothed image; writes row j.
inline void smoothColumns(const std::uint16_t* const* rows, std::uint16_t* __restrict out, int x0,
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

// The full-resolution smoothing of a block of H x W pixels at `in` (stride in bytes) into `out`
// (stride in pixels); `blur` holds H + 4 rows of W. Sizes known here let the loops vectorise
// whole.
template <int W, int H>
inline void smoothBlock(const std::uint8_t* in, int inStride, std::uint16_t* __restrict blur,
                        std::uint16_t* out, int outStride) {
  for (int r = 0; r < H + 4; ++r)
    smoothRow(in + std::ptrdiff_t(r - 2) * inStride, blur + r * W, 0, W);
  for (int r = 0; r < H; ++r) {
    const std::uint16_t* rows[5] = {blur + r * W, blur + (r + 1) * W, blur + (r + 2) * W,
                                    blur + (r + 3) * W, blur + (r + 4) * W};
    smoothColumns(rows, out + std::ptrdiff_t(r) * outStride, 0, W);
  }
}

SYCLOP_VECTOR_CLONES
void smoothPatchPixels(const std::uint8_t* in, int inStride, std::uint16_t* blur,
                       std::uint16_t* out, int outStride) {
  smoothBlock<kPatchW, kPatchH>(in, inStride, blur, out, outStride);
}

SYCLOP_VECTOR_CLONES
void smoothWindowPixels(const std::uint8_t* in, int inStride, std::uint16_t* blur,
                        std::uint16_t* out, int outStride) {
  smoothBlock<kWindowW, kWindowH>(in, inStride, blur, out, outStride);
}

// The saddle strength of pixel p of an image smoothed to 16 x grey (stride in pixels):
// 16 (Ixy^2 - Ixx Iyy), and in *trace4 4 (Ixx + Iyy).
inline std::int32_t saddleAt(const std::uint16_t* p, int stride, std::int32_t* trace4) {
  const std::uint16_t* up = p - stride;
  const std::uint16_t* dn = p + stride;
  // In int16 lanes: |4 Ixx|, |4 Iyy| <= 4 * 2 * 4080 = 32640 and |4 Ixy| <= 2 * 4080 fit; only the
  // products need 32 bits.
  const std::int16_t ixx4 = std::int16_t(4 * (p[1] - 2 * p[0] + p[-1]));
  const std::int16_t iyy4 = std::int16_t(4 * (up[0] - 2 * p[0] + dn[0]));
  const std::int16_t ixy4 = std::int16_t(dn[1] - dn[-1] - up[1] + up[-1]);
  *trace4 = std::int32_t(ixx4) + iyy4;
  return std::int32_t(ixy4) * ixy4 - std::int32_t(ixx4) * iyy4;
}

inline std::int32_t saddleAt(const std::uint16_t* p, int stride) {
  std::int32_t trace4;
  return saddleAt(p, stride, &trace4);
}

// A candidate's Hessian eigenvalues l1 > 0 > l2 are of one size: -l1 l2 > kBalance (l1 + l2)^2.
// At the centre of an X-corner whose edges cross at an angle a, |l2| / l1 = tan^2(a / 2) (the
// blurred corner's Hessian is along n1 n2' + n2 n1' of the edge normals), which passes from
// about 42 degrees on; the extraction tests' corners cross at 40 to 90 degrees and pass. On the
// flank of an edge l1 is the edge's and l2 only noise, the ratio about noise / contrast: those
// pixels, all along the frame's edges once the strength floor follows the noise, are no
// candidates. It depends on no grey level. On the recorded frames (valgrind, per frame): 2.21 M
// instructions at 0.04, 2.08 M at 0.1, 1.95 M at 0.2.
constexpr float kBalance = 0.2f;

// The saddle strength of row p, and hot[i] = 1 where it exceeds the threshold and is balanced:
// most of a row is not, and the maxima are then searched among the hot columns only, a word at a
// time.
SYCLOP_VECTOR_CLONES
void saddleRow(const std::uint16_t* __restrict p, int stride, std::int32_t threshold,
               std::int32_t* __restrict out, std::uint8_t* __restrict hot, int x0, int x1) {
  for (int i = x0; i < x1; ++i) {
    std::int32_t trace4;
    const std::int32_t r = saddleAt(p + i, stride, &trace4);
    const float t = float(trace4);
    out[i] = r;
    hot[i] = std::uint8_t((r > threshold) & (float(r) > kBalance * t * t));
  }
}

// Whether the response of row o at column i, above the threshold, is a local maximum against
// rows up and dn (ties go to the first pixel in raster order); branch-free.
inline bool isMaximum(const std::int32_t* o, const std::int32_t* up, const std::int32_t* dn,
                      int i) {
  const std::int32_t r = o[i];
  return (r > o[i - 1]) & (r >= o[i + 1]) & (r > up[i - 1]) & (r > up[i]) & (r > up[i + 1]) &
         (r >= dn[i - 1]) & (r >= dn[i]) & (r >= dn[i + 1]);
}

// Catmull-Rom weights of the 4 samples about t in [0, 1) and of the derivative; bilinear
// interpolation would bias the symmetry fit of refine() by up to ~0.05 px on sharp corners.
void catmullRom(float t, float* w, float* dw) {
  const float t2 = t * t;
  const float t3 = t2 * t;
  w[0] = 0.5f * (-t3 + 2 * t2 - t);
  w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5f * (-3 * t3 + 4 * t2 + t);
  w[3] = 0.5f * (t3 - t2);
  dw[0] = 0.5f * (-3 * t2 + 4 * t - 1);
  dw[1] = 0.5f * (9 * t2 - 10 * t);
  dw[2] = 0.5f * (-9 * t2 + 8 * t + 1);
  dw[3] = 0.5f * (3 * t2 - 2 * t);
}

// Offset in [-0.5, 0.5] of the peak of the parabola through (-1, a), (0, b), (1, c), b >= a, c.
float peakOffset(std::int32_t a, std::int32_t b, std::int32_t c) {
  const float curvature = float(a) - 2.0f * float(b) + float(c);
  if (!(curvature < 0)) return 0;
  return std::clamp(0.5f * (float(a) - float(c)) / curvature, -0.5f, 0.5f);
}

}  // namespace

LandmarkExtractor::LandmarkExtractor(const SensorModel<double>& sensor,
                                     const ExtractorConfig& config)
    : config_(config),
      width_(sensor.params().width),
      height_(sensor.params().height),
      halfWidth_(width_ / 2),
      halfHeight_(height_ / 2) {
  // Out-of-range (and NaN) settings are brought into range. The rings about a fitted point (up
  // to 2.5 px from its maximum) stay in the maximum's window.
  const auto within = [](float x, float lo, float hi) { return x >= lo ? std::min(x, hi) : lo; };
  config_.minStrength = within(config_.minStrength, 0.0f, 1e6f);
  config_.minRelativeStrength = within(config_.minRelativeStrength, 0.0f, 1.0f);
  config_.noiseStrength = within(config_.noiseStrength, 0.0f, 1e4f);
  config_.minContrast = within(config_.minContrast, 0.0f, 255.0f);
  config_.noiseContrast = within(config_.noiseContrast, 0.0f, 100.0f);
  config_.ringRadius = within(config_.ringRadius, 1.0f, float(kMaxRingRadius));
  config_.rimMargin = std::clamp(config_.rimMargin, 0, 1000);
  config_.innerRadius = std::clamp(config_.innerRadius, 0, 10000);
  config_.maxCandidates = std::max(config_.maxCandidates, 1);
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
  apexU_ = float(apex.x());
  apexV_ = float(apex.y());
  const int m = std::max(config_.rimMargin, 1);
  const auto inDisc = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < width_ && j < height_ && disc[size_t(j) * width_ + i];
  };
  // A candidate's full-resolution window and its smoothing (2 px) stay inside the frame.
  const int border = kWindowLeft + 2;
  spans_.assign(height_, Span{0, 0});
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
    spans_[j] = s;
  }
  fullQuickR_ = std::max(1, int(std::lround(config_.ringRadius)));
  fullQuickD_ = std::max(1, int(std::lround(config_.ringRadius * 0.7071f)));
  quickR_ = std::max(1, int(std::lround(config_.ringRadius / 2)));
  quickD_ = std::max(1, int(std::lround(config_.ringRadius / 2 * 0.7071f)));
  // Half pixels whose four pixels are all in the search region, and the box about them that the
  // saddle strength (2 half pixels) and the quick ring test read.
  const int pad = std::max(2, quickR_);
  halfSpans_.assign(halfHeight_, Span{0, 0});
  boxX0_ = halfWidth_;
  boxY0_ = halfHeight_;
  boxX1_ = 0;
  boxY1_ = 0;
  for (int j = 0; j < halfHeight_; ++j) {
    const Span a = spans_[2 * j];
    const Span b = spans_[2 * j + 1];
    const Span s{(std::max(a.begin, b.begin) + 1) / 2, std::min(a.end, b.end) / 2};
    if (a.end <= a.begin || b.end <= b.begin || s.end <= s.begin) continue;
    halfSpans_[j] = s;
    boxX0_ = std::min(boxX0_, s.begin - pad);
    boxX1_ = std::max(boxX1_, s.end + pad);
    boxY0_ = std::min(boxY0_, j - pad);
    boxY1_ = std::max(boxY1_, j + 1 + pad);
  }
  // The 2 x 2 sums reach one half pixel beyond the box on every side.
  boxX0_ = std::max(boxX0_, 1);
  boxY0_ = std::max(boxY0_, 1);
  boxX1_ = std::min(boxX1_, halfWidth_ - 1);
  boxY1_ = std::min(boxY1_, halfHeight_ - 1);
  // The response of row j is needed where the maximum test of rows j - 1 .. j + 1 reads it.
  responseSpans_.assign(halfHeight_, Span{0, 0});
  for (int j = 1; j + 1 < halfHeight_; ++j) {
    Span r{halfWidth_, 0};
    for (int k = j - 1; k <= j + 1; ++k)
      if (halfSpans_[k].end > halfSpans_[k].begin)
        r.begin = std::min(r.begin, halfSpans_[k].begin - 1),
        r.end = std::max(r.end, halfSpans_[k].end + 1);
    if (r.end > r.begin) responseSpans_[j] = r;
  }
  // The half rows stream through small rings: the quick ring test of row j reads the smoothed
  // half image down to row j + lag_, and the maximum test the responses of rows j - 1 .. j + 1.
  lag_ = std::max(2, quickR_);
  halfSum_.assign(size_t(halfWidth_), 0);
  rowBlur_.assign(size_t(halfWidth_) * kBlurRows, 0);
  halfSmooth_.assign(size_t(halfWidth_) * halfHeight_, 0);
  response_.assign(size_t(halfWidth_) * (lag_ + 2), 0);
  // Whole words of flags can be read from any span start (rounded down to 8) to its end.
  hot_.assign(size_t(halfWidth_ + 8) * (lag_ + 2), 0);
  // The noise blocks: whole in the search region (convex, so its first and last rows tell).
  for (int j = 0; j + kNoiseBlock <= height_; j += kNoiseStep) {
    const Span top = spans_[j];
    const Span bottom = spans_[j + kNoiseBlock - 1];
    const int begin = std::max(top.begin, bottom.begin);
    const int end = std::min(top.end, bottom.end);
    for (int i = begin; i + kNoiseBlock <= end; i += kNoiseStep)
      noiseBlocks_.push_back(j * width_ + i);
  }
  noiseEnergy_.assign(noiseBlocks_.size(), 0);
  // A candidate's strength against its quick ring's range (16 x grey), in response units.
  candidateShape_ = kCandidateShape * config_.minRelativeStrength * kHalfScale * kResponseScale *
                    kSmoothToGrey * kSmoothToGrey;
  candidates_.reserve(size_t(config_.maxCandidates));
  blockBlur_.assign(size_t(std::max(kWindowW * (kWindowH + 4), kPatchW * (kPatchH + 4))), 0);
  climbed_.reserve(size_t(config_.maxCandidates));
  accepted_.reserve(size_t(config_.maxCandidates));
  smooth_.assign(size_t(width_) * height_, 0);
  for (int k = 0; k < kRingSamples; ++k) {
    const float a = float(k) * (2.0f * kPi<float> / kRingSamples);
    ring_[k] = {config_.ringRadius * std::cos(a), config_.ringRadius * std::sin(a), 0};
  }
}

// The frame's noise sigma (grey levels), from the 2 x 2 mixed difference
// d = p(i, j) - p(i + 1, j) - p(i, j + 1) + p(i + 1, j + 1), which is 0 on any plane (vignetting,
// shading) and has var d = 4 sigma^2 for white noise. Each noise block (8 x 8 px, every 40 px
// of the search region) gives the mean of d^2 over its 16 disjoint 2 x 2 cells; a block on an
// edge or a motif gives more, so the estimate is the lowest tenth of the blocks, which for
// noise alone is 4 sigma^2 times the first decile of chi^2(16) / 16 (0.5487). Taking the median
// of single differences instead read 2.8 for the recorded frames' noise of 2 (the motifs'
// edges), the blocks 2.3. Blocks with a clipped pixel (0 or 255) are left out, since clipping
// takes the noise away; with whites clipped few blocks are left, and mostly on edges, which the
// decile (rather than the quartile) still passes over, down to a tenth of the blocks.
float LandmarkExtractor::estimateNoise(const ImageView& frame) {
  int n = 0;
  for (const std::int32_t origin : noiseBlocks_) {
    const std::uint8_t* p = frame.row(origin / width_) + origin % width_;
    std::int32_t sum = 0;
    bool clipped = false;
    for (int y = 0; y < kNoiseBlock; y += 2, p += 2 * frame.stride)
      for (int x = 0; x < kNoiseBlock; x += 2) {
        const int a = p[x];
        const int b = p[x + 1];
        const int c = p[x + frame.stride];
        const int e = p[x + frame.stride + 1];
        const int d = a - b - c + e;
        sum += d * d;
        // 0 or 255: (v - 1) mod 256 >= 254.
        clipped |= (std::uint8_t(a - 1) >= 254) | (std::uint8_t(b - 1) >= 254) |
                   (std::uint8_t(c - 1) >= 254) | (std::uint8_t(e - 1) >= 254);
      }
    if (!clipped) noiseEnergy_[size_t(n++)] = sum;
  }
  // Too few blocks left (most of the disc clipped) to tell the noise from the motifs: the noise
  // is taken as unknown, and the absolute floors apply.
  if (n < int(noiseBlocks_.size()) / 10 || n == 0) return 0;
  const auto decile = noiseEnergy_.begin() + n / 10;
  std::nth_element(noiseEnergy_.begin(), decile, noiseEnergy_.begin() + n);
  constexpr float kCells = float(kNoiseBlock * kNoiseBlock / 4);
  constexpr float kChi2FirstDecile = 0.5487f;  // of chi^2(16) / 16
  return std::sqrt(float(*decile) / (kCells * 4.0f * kChi2FirstDecile));
}

// Smooths the full-resolution frame in the window of pixel (i, j) (windows may overlap, and
// smoothing a pixel twice writes the same value); false when the window leaves the frame.
bool LandmarkExtractor::smoothWindow(const ImageView& frame, int i, int j) {
  const int x0 = i - kWindowLeft;
  const int y0 = j - kReach;
  if (x0 < 2 || y0 < 2 || x0 + kWindowW > width_ - 2 || y0 + kWindowH > height_ - 2) return false;
  smoothWindowPixels(frame.row(y0) + x0, frame.stride, blockBlur_.data(),
                     &smooth_[size_t(y0) * width_ + x0], width_);
  return true;
}

// From pixel (i, j) uphill on the full-resolution saddle strength to its maximum, which must
// lie within kClimb px; returns the strength there (0 when there is none) and moves (i, j) to it.
std::int32_t LandmarkExtractor::climbToMaximum(const ImageView& frame, int* i, int* j) {
  const int i0 = *i;
  const int j0 = *j;
  const int x0 = i0 - kPatchReach;
  const int y0 = j0 - kPatchReach;
  if (x0 < 2 || y0 < 2 || x0 + kPatchW > width_ - 2 || y0 + kPatchH > height_ - 2) return 0;
  smoothPatchPixels(frame.row(y0) + x0, frame.stride, blockBlur_.data(),
                    &smooth_[size_t(y0) * width_ + x0], width_);
  const auto strength = [&](int x, int y) {
    return saddleAt(&smooth_[size_t(y) * width_ + x], width_);
  };
  int ci = i0;
  int cj = j0;
  std::int32_t best = strength(ci, cj);
  for (;;) {
    int bi = ci;
    int bj = cj;
    std::int32_t top = best;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx != 0 || dy != 0)
          if (const std::int32_t r = strength(ci + dx, cj + dy); r > top) {
            top = r;
            bi = ci + dx;
            bj = cj + dy;
          }
    if (bi == ci && bj == cj) break;
    if (std::abs(bi - i0) > kClimb || std::abs(bj - j0) > kClimb) return 0;
    ci = bi;
    cj = bj;
    best = top;
  }
  *i = ci, *j = cj;
  return best;
}

// Bilinear interpolation of the smoothed frame at (u, v), in grey levels.
float LandmarkExtractor::smoothedAt(float u, float v) const {
  const int i = int(std::floor(u));
  const int j = int(std::floor(v));
  const float fu = u - float(i);
  const float fv = v - float(j);
  const std::uint16_t* p = &smooth_[size_t(j) * width_ + i];
  return kSmoothToGrey * ((1 - fv) * ((1 - fu) * float(p[0]) + fu * float(p[1])) +
                          fv * ((1 - fu) * float(p[width_]) + fu * float(p[width_ + 1])));
}

// In the search region: the pixel nearest (u, v) in the spans and out of the apex's disc.
bool LandmarkExtractor::inRegion(float u, float v) const {
  const int i = int(std::lround(u));
  const int j = int(std::lround(v));
  if (j < 0 || j >= height_ || i < spans_[j].begin || i >= spans_[j].end) return false;
  const float du = u - apexU_;
  const float dv = v - apexV_;
  return du * du + dv * dv >= float(config_.innerRadius * config_.innerRadius);
}

// Four alternating sectors around pixel p of a smoothed image of row stride w: point symmetry
// on 8 grid neighbours at distance r (d along the diagonals), with enough contrast. At an
// X-corner opposite samples agree; on the flank of a blob or an edge they differ by the
// contrast. No interpolation. Returns the samples' range (16 x grey), or 0 when it fails.
int LandmarkExtractor::quickSymmetryTest(const std::uint16_t* p, int w, int r, int d,
                                         float minContrast) {
  const int a[4][2] = {{p[r], p[-r]},
                       {p[r * w], p[-r * w]},
                       {p[d * w + d], p[-d * w - d]},
                       {p[d * w - d], p[-d * w + d]}};
  int lo = 1 << 30;
  int hi = -1;
  int asym = 0;
  for (const auto& pair : a) {
    lo = std::min({lo, pair[0], pair[1]});
    hi = std::max({hi, pair[0], pair[1]});
    asym += std::abs(pair[0] - pair[1]);
  }
  const int range = hi - lo;
  const bool pass = float(range) * kSmoothToGrey >= minContrast && asym <= 2 * range && range > 0;
  return pass ? range : 0;
}

// The ring of kRingSamples about (u, v) of the smoothed frame: enough contrast, point-symmetric,
// a mid-grey centre, four sectors. Returns the ring's grey-level range, or 0 when it fails. Its
// symmetry tests are fractions of that range, so they do not depend on the grey levels.
float LandmarkExtractor::sectorTest(float u, float v) const {
  float s[kRingSamples];
  float lo = 1e9f;
  float hi = -1e9f;
  float mean = 0;
  for (int k = 0; k < kRingSamples; ++k) {
    s[k] = smoothedAt(u + ring_[k].u, v + ring_[k].v);
    lo = std::min(lo, s[k]);
    hi = std::max(hi, s[k]);
    mean += s[k];
  }
  mean /= kRingSamples;
  const float range = hi - lo;
  if (!(range >= minContrast_) || !(range > 0)) return 0;
  float asym = 0;
  for (int k = 0; k < kRingSamples / 2; ++k) asym += std::abs(s[k] - s[k + kRingSamples / 2]);
  if (asym / (kRingSamples / 2) > 0.35f * range) return 0;
  // At an X-corner the centre is mid-grey; on a dark or bright band (which also shows four
  // point-symmetric sectors) it is not. Under an isotropic blur the centre of an X-corner is
  // the mean of its ring; a grey curve applied after the blur keeps the order of the values but
  // not the mean, and clipped whites (or blacks) move the centre towards the clipped side by up
  // to a third of the range. A ring within 5 grey levels of the clip levels (noise on a clipped
  // white averages a little below 255) is therefore judged by ranks: as
  // many samples must be darker than the centre as are darker than the middle grey, within a
  // quarter of the ring, and the centre must keep off the dark and bright levels by 0.15 of the
  // range (on a band it is as dark, or as bright, as the band).
  const float centre = smoothedAt(u, v);
  if (hi > 250.0f || lo < 5.0f) {
    const float middle = 0.5f * (lo + hi);
    int belowCentre = 0;
    int belowMiddle = 0;
    for (const float x : s) {
      belowCentre += x < centre;
      belowMiddle += x < middle;
    }
    if (4 * std::abs(belowCentre - belowMiddle) > kRingSamples) return 0;
    if (centre < lo + 0.15f * range || centre > hi - 0.15f * range) return 0;
  } else if (std::abs(centre - mean) > 0.2f * range) {
    return 0;
  }
  // Sign changes about the mean, with a dead band so noise at a sector boundary counts once.
  int changes = 0;
  int last = 0;
  int first = 0;
  const float band = 0.15f * range;
  for (int k = 0; k < kRingSamples; ++k) {
    const int sign = s[k] > mean + band ? 1 : (s[k] < mean - band ? -1 : 0);
    if (sign == 0) continue;
    if (first == 0) first = sign;
    if (last != 0 && sign != last) ++changes;
    last = sign;
  }
  if (last != 0 && first != 0 && last != first) ++changes;
  return changes == 4 ? range : 0;
}

// Sub-pixel X-corner position q. Two edge lines crossing at q, blurred by any symmetric kernel
// and seen through any locally affine warp, give an image that is point-symmetric about q:
// S(q + d) = S(q - d). Gauss-Newton on r_d(q) = S(q + d) - S(q - d) over a window of integer
// offsets d (each pair once, Gaussian weights) finds that centre whatever the crossing angle.
// All samples q + d share q's fractional part, hence their Catmull-Rom weights: per iteration
// the smoothed image is interpolated along the rows once, then down the columns.
bool LandmarkExtractor::refine(float* u, float* v) const {
  constexpr int kHalf = 5;
  constexpr int kSide = 2 * kHalf + 1;
  constexpr int kRows = kSide + 3;
  static const auto kWeight = [] {
    std::array<std::array<float, kSide>, kHalf + 1> w{};
    for (int dy = 0; dy <= kHalf; ++dy)
      for (int dx = -kHalf; dx <= kHalf; ++dx)
        w[dy][dx + kHalf] = std::exp(-float(dx * dx + dy * dy) / (2.0f * 3.0f * 3.0f));
    return w;
  }();
  const float u0 = *u;
  const float v0 = *v;
  float qu = u0;
  float qv = v0;
  for (int it = 0; it < 8; ++it) {
    const int i = int(std::floor(qu));
    const int j = int(std::floor(qv));
    float wu[4], dwu[4], wv[4], dwv[4];
    catmullRom(qu - float(i), wu, dwu);
    catmullRom(qv - float(j), wv, dwv);
    // Along the rows j - kHalf - 1 .. j + kHalf + 2: value and u-derivative at i + dx + fu.
    float row[kRows][kSide], rowDu[kRows][kSide];
    for (int r = 0; r < kRows; ++r) {
      const std::uint16_t* p = &smooth_[size_t(j - kHalf - 1 + r) * width_ + (i - kHalf - 1)];
      for (int c = 0; c < kSide; ++c) {
        const float a = p[c];
        const float b = p[c + 1];
        const float d = p[c + 2];
        const float e = p[c + 3];
        row[r][c] = wu[0] * a + wu[1] * b + wu[2] * d + wu[3] * e;
        rowDu[r][c] = dwu[0] * a + dwu[1] * b + dwu[2] * d + dwu[3] * e;
      }
    }
    // Down the columns: S, dS/du, dS/dv at q + (dx, dy), index [dy + kHalf][dx + kHalf].
    float val[kSide][kSide], gu[kSide][kSide], gv[kSide][kSide];
    for (int y = 0; y < kSide; ++y)
      for (int c = 0; c < kSide; ++c) {
        float s0 = 0;
        float s1 = 0;
        float s2 = 0;
        for (int k = 0; k < 4; ++k) {
          s0 += wv[k] * row[y + k][c];
          s1 += wv[k] * rowDu[y + k][c];
          s2 += dwv[k] * row[y + k][c];
        }
        val[y][c] = s0;
        gu[y][c] = s1;
        gv[y][c] = s2;
      }
    float a11 = 0;
    float a12 = 0;
    float a22 = 0;
    float b1 = 0;
    float b2 = 0;
    for (int dy = 0; dy <= kHalf; ++dy)
      for (int dx = -kHalf; dx <= kHalf; ++dx) {
        if (dy == 0 && dx <= 0) continue;
        const int py = kHalf + dy;
        const int px = kHalf + dx;
        const int my = kHalf - dy;
        const int mx = kHalf - dx;
        const float w = kWeight[dy][dx + kHalf];
        const float r = val[py][px] - val[my][mx];
        const float ju = gu[py][px] - gu[my][mx];
        const float jv = gv[py][px] - gv[my][mx];
        a11 += w * ju * ju;
        a12 += w * ju * jv;
        a22 += w * jv * jv;
        b1 += w * ju * r;
        b2 += w * jv * r;
      }
    const float det = a11 * a22 - a12 * a12;
    if (!(det > 1e-6f * (a11 + a22) * (a11 + a22))) return false;
    float su = -(a22 * b1 - a12 * b2) / det;
    float sv = -(a11 * b2 - a12 * b1) / det;
    const float n = std::abs(su) + std::abs(sv);
    if (n > 1.0f) su /= n, sv /= n;  // at most one pixel per step
    qu += su;
    qv += sv;
    if (std::abs(qu - u0) > 2.5f || std::abs(qv - v0) > 2.5f) return false;
    if (n < 1e-3f) break;
  }
  *u = qu, *v = qv;
  return true;
}

// Local maxima of half row j above the threshold that pass the cheap ring test (most maxima on
// edges, blobs and the mirror's rim stop there), the strongest maxCandidates kept, at
// full-resolution coordinates.
// The flags are read as little-endian words: byte k of a word is bit 8 k onwards.
static_assert(std::endian::native == std::endian::little);

void LandmarkExtractor::findCandidates(int j) {
  const Span s = halfSpans_[j];
  const std::int32_t* o = responseRow(j);
  const std::int32_t* up = responseRow(j - 1);
  const std::int32_t* dn = responseRow(j + 1);
  const std::uint8_t* hot = hotRow(j);
  const float r2Inner = float(config_.innerRadius * config_.innerRadius);
  for (int i0 = s.begin & ~7; i0 < s.end; i0 += 8) {
    std::uint64_t word;
    std::memcpy(&word, hot + i0, sizeof word);
    for (; word != 0; word &= word - 1) {
      const int i = i0 + std::countr_zero(word) / 8;
      if (i < s.begin || i >= s.end || !isMaximum(o, up, dn, i)) continue;
      const int range = quickSymmetryTest(&halfSmooth_[size_t(j) * halfWidth_ + i], halfWidth_,
                                          quickR_, quickD_, kCandidateContrast * minContrast_);
      const std::int32_t r = o[i];
      if (range == 0 || float(r) < candidateShape_ * float(range) * float(range)) continue;
      // Half pixel i covers pixels 2i and 2i + 1: its centre is at 2i + 0.5.
      const float u = 2.0f * (float(i) + peakOffset(o[i - 1], r, o[i + 1])) + 0.5f;
      const float v = 2.0f * (float(j) + peakOffset(up[i], r, dn[i])) + 0.5f;
      const float du = u - apexU_;
      const float dv = v - apexV_;
      if (du * du + dv * dv < r2Inner) continue;
      const ImagePoint c{u, v, float(r) / (kHalfScale * kResponseScale)};
      // Appended until the capacity is reached, then kept as a min-heap of the strongest.
      if (int(candidates_.size()) < config_.maxCandidates) {
        candidates_.push_back(c);
        if (int(candidates_.size()) == config_.maxCandidates)
          std::make_heap(candidates_.begin(), candidates_.end(), strongerFirst);
      } else if (c.strength > candidates_.front().strength) {
        std::pop_heap(candidates_.begin(), candidates_.end(), strongerFirst);
        candidates_.back() = c;
        std::push_heap(candidates_.begin(), candidates_.end(), strongerFirst);
      }
    }
  }
}

int LandmarkExtractor::extract(const ImageView& frame, std::span<ImagePoint> out) {
  if (frame.width != width_ || frame.height != height_ || frame.data == nullptr) return -1;
  // One pass down the half rows, each stage as soon as its input rows are there, so that the
  // rows in flight stay in cache: the 2 x 2 sums and their smoothing along half row y, then
  // down the columns for row y - 1, the saddle strength of row y - 2, the maxima of row
  // y - 1 - lag_.
  // This frame's floors: the configured ones, raised to the noise's (not estimated when no
  // floor follows it: the bright extraction's absolute thresholds).
  const bool noiseMatters = config_.noiseStrength > 0 || config_.noiseContrast > 0;
  noiseSigma_ = noiseMatters ? estimateNoise(frame) : 0;
  minStrength_ = std::max(config_.minStrength, config_.noiseStrength * noiseSigma_ * noiseSigma_);
  minContrast_ = std::max(config_.minContrast, config_.noiseContrast * noiseSigma_);
  candidateThreshold_ =
      std::int32_t(std::min(kCandidateStrength * minStrength_ * kHalfScale * kResponseScale, 2e9f));
  candidates_.clear();
  const int w = halfWidth_;
  const auto blurRow = [&](int y) { return &rowBlur_[size_t(y % kBlurRows) * w]; };
  int nextMaxima = boxY0_;
  for (int y = boxY0_ - 1; y < boxY1_ + 1; ++y) {
    halfSumRow(frame.row(2 * y), frame.row(2 * y + 1), halfSum_.data(), boxX0_ - 1, boxX1_ + 1);
    smoothHalfRow(halfSum_.data(), blurRow(y), boxX0_, boxX1_);
    const int js = y - 1;
    if (js < boxY0_) continue;
    smoothHalfColumns(blurRow(js - 1), blurRow(js), blurRow(js + 1), &halfSmooth_[size_t(js) * w],
                      boxX0_, boxX1_);
    const int jr = js - 1;
    const Span rs = responseSpans_[jr];
    if (jr > boxY0_ && rs.end > rs.begin)
      saddleRow(&halfSmooth_[size_t(jr) * w], w, candidateThreshold_, responseRow(jr), hotRow(jr),
                rs.begin, rs.end);
    for (; nextMaxima <= js - lag_; ++nextMaxima)
      if (halfSpans_[nextMaxima].end > halfSpans_[nextMaxima].begin) findCandidates(nextMaxima);
  }
  for (; nextMaxima < boxY1_; ++nextMaxima)
    if (halfSpans_[nextMaxima].end > halfSpans_[nextMaxima].begin) findCandidates(nextMaxima);
  std::sort(candidates_.begin(), candidates_.end(), strongerFirst);  // strongest first

  // Each candidate on the full-resolution frame, smoothed only about the candidates: the
  // saddle maximum there, its strength and quick ring test, then the sector test, the
  // sub-pixel fit and the sector test again at the fitted point, and last the strength against
  // the contrast the ring saw (the shape).
  climbed_.clear();
  accepted_.clear();
  for (const ImagePoint& c : candidates_) {
    int i = int(c.u);
    int j = int(c.v);
    const std::int32_t r = climbToMaximum(frame, &i, &j);
    if (!(float(r) > minStrength_ * kResponseScale) || !inRegion(float(i), float(j))) continue;
    const std::int32_t at = j * width_ + i;  // two candidates often climb to one maximum
    if (std::find(climbed_.begin(), climbed_.end(), at) != climbed_.end()) continue;
    climbed_.push_back(at);
    float u = float(i);
    float v = float(j);
    const float strength = float(r) / kResponseScale;
    // S / C^2 with the contrast C of the ring, at the maximum and at the fitted point.
    const auto shaped = [&](float contrast) {
      return contrast > 0 && strength >= config_.minRelativeStrength * contrast * contrast;
    };
    if (smoothWindow(frame, i, j) &&
        quickSymmetryTest(&smooth_[size_t(at)], width_, fullQuickR_, fullQuickD_, minContrast_) &&
        shaped(sectorTest(u, v)) && refine(&u, &v) && shaped(sectorTest(u, v)))
      accepted_.push_back(ImagePoint{u, v, strength});
  }
  // The strongest first, by their full-resolution strength; of two maxima of one saddle, which
  // refine to the same point, the stronger.
  std::sort(accepted_.begin(), accepted_.end(), strongerFirst);
  int n = 0;
  for (const ImagePoint& p : accepted_) {
    if (n == int(out.size())) break;
    bool duplicate = false;
    for (int k = 0; k < n && !duplicate; ++k)
      duplicate = std::abs(out[k].u - p.u) < 1.5f && std::abs(out[k].v - p.v) < 1.5f;
    if (!duplicate) out[n++] = p;
  }
  return n;
}

}  // namespace syclop
