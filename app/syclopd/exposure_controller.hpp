// The firmware's exposure: a small controller in the loop that keeps the mirror disc's
// brightness on target and the landmarks' whites unclipped, by setting the camera's exposure
// time and gain (hal ExposureControl). Fixed allocation, rate-limited, bounded steps.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/hal/exposure_control.hpp"
#include "syclop/hal/log.hpp"

namespace syclop {

// The [exposure] keys of syclopd's configuration (board/README.md).
struct ExposureLimits {
  bool enabled = false;
  double targetBrightness = 100;  // grey level: the mean of the mirror disc's samples
  double tolerance = 10;          // grey levels either side of the target that need no change
  double whiteLevel = 235;        // the disc's 98th percentile is kept at or below it (unclipped)
  double minExposureUs = 100;     // microseconds
  double maxExposureUs = 10000;   // the motion blur limit (1 m/s over 20 ms loses frames)
  double minGain = 1;             // the device's gain unit (libcamera: a multiplier)
  double maxGain = 8;
  double maxStep = 2;   // exposure x gain changes by at most this factor (or its inverse) at once
  int everyFrames = 3;  // frames between changes: more than the camera's setting latency
};

// The annulus of the image that shows the room in the mirror: pixels, image frame.
struct MeteringRegion {
  double centreU = 0;
  double centreV = 0;
  double innerRadius = 0;  // the apex's surroundings (the camera's own reflection) left out
  double outerRadius = 0;  // inside the rim's image
  int width = 0;           // the frame size the region is for
  int height = 0;
};

// The region of a calibrated sensor: centred on the apex's image, out to the rim's image (found
// by back-projection) less a margin, from a quarter of that radius.
MeteringRegion meteringRegion(const SensorModel<double>& sensor);

// What one frame's samples showed, grey levels.
struct Metering {
  int samples = 0;
  double mean = 0;
  int low = 0;   // 2nd percentile: the landmarks' blacks
  int high = 0;  // 98th percentile: their whites
  int contrast() const { return high - low; }
};

struct ExposureCounters {
  std::uint64_t frames = 0;            // frames measured
  std::uint64_t changes = 0;           // settings sent to the camera
  std::uint64_t directionChanges = 0;  // a brighter change after a darker one or the reverse
  std::uint64_t refused = 0;           // setExposure() refused by the device
};

class ExposureController {
 public:
  static constexpr int kMaxSamples = 4096;

  // `control` null or offering neither control: observe() does nothing, said once in the log.
  // Allocates its samples here, nothing afterwards.
  ExposureController(const ExposureLimits& limits, const MeteringRegion& region,
                     ExposureControl* control, Log& log);

  // One frame from the camera: measured; every `everyFrames` frames the setting may change.
  void observe(const ImageView& frame);

  const Metering& lastMetering() const { return last_; }
  const ExposureSetting& setting() const { return setting_; }
  const ExposureCounters& counters() const { return counters_; }

 private:
  struct Sample {
    std::uint16_t u;
    std::uint16_t v;
  };
  struct Span {
    double min;
    double max;
  };

  Metering measure(const ImageView& frame) const;
  // The factor on exposure x gain this metering asks for; 1 inside the dead band.
  double wantedFactor(const Metering& metering) const;
  // Spends `factor` on exposure first (brighter) or gain first (darker), within the limits.
  ExposureSetting distribute(double factor, const Span& exposure, const Span& gain) const;
  bool haveControls(const ExposureRanges& ranges);
  void send();  // setting_ to the camera, a refusal counted and logged

  ExposureLimits limits_;
  MeteringRegion region_;
  ExposureControl* control_;
  Log& log_;
  std::vector<Sample> samples_;
  Metering last_;
  ExposureSetting setting_;
  bool started_ = false;  // setting_ holds the device's or our last value
  bool toldNone_ = false;
  bool refusing_ = false;  // the last setExposure() failed (logged once until one succeeds)
  int lastDirection_ = 0;  // +1 brighter, -1 darker, 0 none yet
  int framesSinceChange_ = 0;
  ExposureCounters counters_;
};

}  // namespace syclop
