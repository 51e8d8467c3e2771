// Landmark extraction: X-corners (saddle points of the image) inside the mirror disc, sub-pixel.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// One extracted point: pixel coordinates (image frame, SPEC §2) and the saddle strength.
struct ImagePoint {
  float u = 0;
  float v = 0;
  float strength = 0;  // -det(Hessian) of the smoothed image at its saddle maximum, grey^2/px^4
};

// Values out of range are brought into it by the extractor. The thresholds are photometrically
// relative: per frame the extractor estimates the image noise sigma (grey levels), and a point
// must clear, for its saddle strength S (-det H of the smoothed image, grey^2/px^4) and for the
// grey-level range C of its ring (bright minus dark sector),
//   S >= max(minStrength, noiseStrength * sigma^2, minRelativeStrength * C^2)
//   C >= max(minContrast, noiseContrast * sigma).
// S grows as C^2 for a given shape, so the relative term is a test of the shape whatever the gain,
// offset or gamma; the noise terms keep the noise's own saddles out; the absolute floors matter
// on nearly noise-free frames. A 25-grey target gives S of about 10 and C of about 20; the
// recorded frames' noise (2 grey levels) reads as sigma 2.3. sigma is 0 (unknown) when most of
// the disc is clipped.
struct ExtractorConfig {
  float minStrength = 5.0f;            // absolute floor of S (0 .. 1e6); a 200-grey corner: ~1400
  float minRelativeStrength = 0.010f;  // S / C^2 (0 .. 1, 1/px^4); landmarks: 0.02 .. 0.035
  float noiseStrength = 0.5f;          // S floor in units of sigma^2 (0 .. 1e4)
  float minContrast = 12.0f;           // grey levels, floor of C (0 .. 255)
  float noiseContrast = 4.0f;          // C floor in units of sigma (0 .. 100)
  float ringRadius = 4.0f;             // px, radius of the sector test around a candidate (1 .. 6)
  int rimMargin = 6;        // px kept clear of the mirror rim (housing edge makes T-junctions)
  int innerRadius = 12;     // px about the apex image left out (camera's own reflection)
  int maxCandidates = 512;  // saddle maxima passing the quick ring test examined per frame
};

// Finds X-corner landmarks in 8-bit frames of one sensor. The constructor sizes every buffer for
// the sensor's frame and mirror disc; extract() then allocates nothing. Design: an X-corner maps to
// an X-corner under the mirror's smooth warp, and a point-symmetric pattern keeps its centre under
// symmetric blur, so the saddle of the smoothed image is the landmark. Saddles come from
// -det(Hessian); a ring test keeps only 4-sector, point-symmetric ones, which L-corners,
// T-junctions, edges and blobs are not. No threshold is an absolute grey level (see
// ExtractorConfig): the ring tests are fractions of the ring's own range and the strength is
// judged against that range squared and the frame's noise, so the gain, black level, gamma and
// vignetting of the camera do not decide what is found.
//
// Two scales: candidates are searched on a half-resolution copy of the disc (a quarter of the
// pixels, and a landmark's squares are several pixels wide at the least), and each one is then
// tested and located on the full-resolution frame, smoothed only in a window about each one.
class LandmarkExtractor {
 public:
  LandmarkExtractor(const SensorModel<double>& sensor, const ExtractorConfig& config);

  // Writes up to out.size() points, strongest first; returns how many. The frame must have the
  // sensor's size (returns -1 otherwise).
  int extract(const ImageView& frame, std::span<ImagePoint> out);

  // Rows of the search region: columns [begin, end) of row j (empty when begin >= end).
  struct Span {
    int begin, end;
  };
  const std::vector<Span>& spans() const { return spans_; }

  // Saddle maxima of the half-resolution image above the threshold that passed the quick ring
  // test in the last frame (for tuning and tests).
  int lastCandidates() const { return int(candidates_.size()); }
  // The noise sigma estimated on the last frame, grey levels (0 when no floor follows the noise).
  float lastNoiseSigma() const { return noiseSigma_; }

 private:
  void findCandidates(int j);
  std::int32_t* responseRow(int j) { return &response_[size_t(j % (lag_ + 2)) * halfWidth_]; }
  std::uint8_t* hotRow(int j) { return &hot_[size_t(j % (lag_ + 2)) * (halfWidth_ + 8)]; }
  float estimateNoise(const ImageView& frame);
  static int quickSymmetryTest(const std::uint16_t* p, int w, int r, int d, float minContrast);
  std::int32_t climbToMaximum(const ImageView& frame, int* i, int* j);
  bool smoothWindow(const ImageView& frame, int i, int j);
  float sectorTest(float u, float v) const;
  float smoothedAt(float u, float v) const;
  bool refine(float* u, float* v) const;
  bool inRegion(float u, float v) const;

  ExtractorConfig config_;
  int width_, height_;
  std::vector<Span> spans_;  // per row, the disc minus margins
  // image of the apex
  float apexU_ = 0;
  float apexV_ = 0;

  // Half resolution: pixel (i, j) is the sum of full-resolution pixels (2i .. 2i+1, 2j .. 2j+1).
  int halfWidth_, halfHeight_;
  std::vector<Span> halfSpans_;      // half pixels whose four pixels are in spans_
  std::vector<Span> responseSpans_;  // per half row, where the maxima read the response
  static constexpr int kBlurRows = 3;
  std::vector<std::uint16_t> halfSum_;     // one row of 2 x 2 sums, 4 x grey
  std::vector<std::uint16_t> rowBlur_;     // ring of half rows smoothed along the row, 16 x grey
  std::vector<std::uint16_t> halfSmooth_;  // smoothed half image, 16 x grey
  std::vector<std::int32_t> response_;     // ring of lag_ + 2 half rows of saddle strength
  std::vector<std::uint8_t> hot_;          // the same rows: 1 where the response is above threshold
  std::int32_t candidateThreshold_ = 0;    // of the response, for a candidate (per frame)
  float minStrength_ = 0;                  // S floor of this frame (config and noise), grey^2/px^4
  float minContrast_ = 0;                  // C floor of this frame, grey levels
  float noiseSigma_ = 0;                   // this frame's, grey levels
  float candidateShape_ = 0;  // a candidate's response needs this times its quick range squared
  std::vector<std::int32_t> noiseBlocks_;  // top-left pixels (j * width + i) of the noise blocks
  std::vector<std::int32_t> noiseEnergy_;  // per block, the sum of squared mixed differences
  int lag_ = 2;                            // rows the maxima wait for the quick ring test
  // offsets of the quick ring test, half pixels
  int quickR_ = 2;
  int quickD_ = 1;
  // and at full resolution
  int fullQuickR_ = 4;
  int fullQuickD_ = 3;
  // half-resolution smoothing box
  int boxX0_ = 0;
  int boxX1_ = 0;
  int boxY0_ = 0;
  int boxY1_ = 0;
  std::vector<ImagePoint> candidates_;  // at full-resolution coordinates; capacity fixed at start

  // Full resolution, smoothed only about each candidate.
  std::vector<std::uint16_t> blockBlur_;  // the block's rows smoothed along the row, 16 x grey
  std::vector<std::uint16_t> smooth_;     // smoothed frame, 16 x grey, valid about candidates
  std::vector<std::int32_t> climbed_;     // saddle maxima examined in this frame (j * width + i)
  std::vector<ImagePoint> accepted_;      // points that passed every test, before the selection
  static constexpr int kRingSamples = 24;
  std::array<ImagePoint, kRingSamples> ring_;  // sample offsets of the sector test
};

}  // namespace syclop
