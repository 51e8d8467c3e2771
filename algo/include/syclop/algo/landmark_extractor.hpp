// Landmark extraction: X-corners (saddle points of the image) inside the mirror disc, sub-pixel.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "syclop/algo/image.hpp"
#include "syclop/algo/sensor.hpp"

namespace syclop {

// One extracted point: pixel coordinates (image frame, SPEC §2) and the saddle strength.
struct ImagePoint {
  float u = 0, v = 0;
  float strength = 0;  // -det(Hessian) of the smoothed image at the point, grey^2/px^4
};

struct ExtractorConfig {
  float minStrength = 300.0f;  // -det H of the smoothed image; a 200-grey corner gives ~1400
  float minContrast = 40.0f;   // grey levels between the bright and dark sectors of the ring
  float ringRadius = 4.0f;     // px, radius of the sector test around a candidate
  int rimMargin = 6;           // px kept clear of the mirror rim (housing edge makes T-junctions)
  int innerRadius = 12;        // px about the apex image left out (camera's own reflection)
  int maxCandidates = 512;     // saddle maxima passing the quick ring test examined per frame
};

// Finds X-corner landmarks in 8-bit frames of one sensor. The constructor sizes every buffer for
// the sensor's frame and mirror disc; extract() then allocates nothing. Design: an X-corner maps to
// an X-corner under the mirror's smooth warp, and a point-symmetric pattern keeps its centre under
// symmetric blur, so the saddle of the smoothed image is the landmark. Saddles come from
// -det(Hessian); a ring test keeps only 4-sector, point-symmetric ones, which L-corners,
// T-junctions, edges and blobs are not.
class LandmarkExtractor {
 public:
  LandmarkExtractor(const SensorModel<double>& sensor, const ExtractorConfig& config);

  // Writes up to out.size() points, strongest first; returns how many. The frame must have the
  // sensor's size (returns -1 otherwise).
  int extract(const ImageView& frame, std::span<ImagePoint> out);

  // Sub-pixel X-corner of the last smoothed frame near (u, v); false when there is none
  // within 2.5 px.
  bool refine(float* u, float* v) const;

  // Rows of the search region: columns [begin, end) of row j (empty when begin >= end).
  struct Span {
    int begin, end;
  };
  const std::vector<Span>& spans() const { return spans_; }

  // Saddle maxima above the threshold that passed the quick ring test in the last frame (for
  // tuning and tests).
  int lastCandidates() const { return int(candidates_.size()); }

 private:
  void findCandidates(int j);
  std::int32_t* responseRow(int j) { return &response_[size_t(j % (lag_ + 2)) * width_]; }
  bool quickSymmetryTest(int i, int j) const;
  bool sectorTest(float u, float v) const;
  float smoothedAt(float u, float v) const;

  ExtractorConfig config_;
  int width_, height_;
  std::vector<Span> spans_;          // per row, the disc minus margins
  std::vector<Span> responseSpans_;  // per row, where the maxima of the spans read the response
  static constexpr int kBlurRows = 5;
  std::vector<std::uint16_t> rowBlur_;  // ring of rows smoothed along the row, 16 x grey
  std::vector<std::uint16_t> smooth_;   // smoothed frame, 16 x grey
  std::vector<std::int32_t> response_;  // ring of lag_ + 2 rows of saddle strength (see source)
  std::vector<std::int32_t> blockMax_;  // per block of 16 columns of one row: the largest response
  int lag_ = 2;                         // rows the maxima wait for the quick ring test
  std::vector<ImagePoint> candidates_;  // capacity fixed at construction
  static constexpr int kRingSamples = 24;
  std::array<ImagePoint, kRingSamples> ring_;          // sample offsets of the sector test
  int boxX0_ = 0, boxX1_ = 0, boxY0_ = 0, boxY1_ = 0;  // smoothing box around the spans
  float apexU_ = 0, apexV_ = 0;                        // image of the apex
};

}  // namespace syclop
