// The exposure controller. The sensor is taken as linear: brightness follows exposure x gain,
// so the factor that brings the mean to its target is target / mean. Each change is bounded
// (maxStep) and followed by everyFrames frames without one, longer than the camera takes to
// apply it, so that every decision sees the result of the one before: the approach is then
// monotone, without overshoot on a linear sensor and without hunting on a clipped one.
#include "exposure_controller.hpp"

#include <algorithm>
#include <cmath>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {

namespace {

constexpr int kRimDirections = 64;  // rays from the apex's image along which the rim is found
constexpr double kRimMarginPx = 6;  // the housing's edge at the rim is no part of the room
constexpr double kInnerFraction = 0.25;
constexpr double kLowQuantile = 0.02;
constexpr double kHighQuantile = 0.98;

}  // namespace

MeteringRegion meteringRegion(const SensorModel<double>& sensor) {
  const SensorParams<double>& p = sensor.params();
  MeteringRegion region;
  region.width = p.width;
  region.height = p.height;
  Vec2<double> apex;
  projectPinhole(p, p.ct, &apex);
  region.centreU = apex.x();
  region.centreV = apex.y();
  // The rim's image is where back-projection stops meeting the mirror; the nearest such point
  // over all directions bounds a disc that is all mirror.
  double rim = double(std::max(p.width, p.height));
  for (int k = 0; k < kRimDirections; ++k) {
    const double angle = 2 * M_PI * k / kRimDirections;
    const double du = std::cos(angle);
    const double dv = std::sin(angle);
    double radius = 1;
    for (; radius < rim; radius += 1) {
      const Vec2<double> pixel(apex.x() + radius * du, apex.y() + radius * dv);
      Ray<double> ray;
      const bool inFrame =
          pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() <= p.width - 1 && pixel.y() <= p.height - 1;
      if (!inFrame || !backProjectCone(sensor, pixel, &ray)) break;
    }
    rim = std::min(rim, radius);
  }
  region.outerRadius = std::max(rim - kRimMarginPx, 0.0);
  region.innerRadius = kInnerFraction * region.outerRadius;
  return region;
}

ExposureController::ExposureController(const ExposureLimits& limits, const MeteringRegion& region,
                                       ExposureControl* control, Log& log)
    : limits_(limits), region_(region), control_(control), log_(log) {
  // A grid over the annulus, its spacing chosen so that at most kMaxSamples points fall in it.
  const double outer = region.outerRadius;
  const double inner = region.innerRadius;
  const double area = M_PI * (outer * outer - inner * inner);
  const int spacing = std::max(1, int(std::ceil(std::sqrt(area / kMaxSamples))));
  samples_.reserve(kMaxSamples);
  for (int v = 0; v < region.height; v += spacing)
    for (int u = 0; u < region.width; u += spacing) {
      const double du = u - region.centreU;
      const double dv = v - region.centreV;
      const double r2 = du * du + dv * dv;
      if (r2 < inner * inner || r2 > outer * outer) continue;
      if (samples_.size() == std::size_t(kMaxSamples)) break;
      samples_.push_back({std::uint16_t(u), std::uint16_t(v)});
    }
}

Metering ExposureController::measure(const ImageView& frame) const {
  std::array<std::uint32_t, 256> histogram{};
  std::uint64_t sum = 0;
  for (const Sample& s : samples_) {
    const std::uint8_t grey = frame.at(s.u, s.v);
    ++histogram[grey];
    sum += grey;
  }
  Metering m;
  m.samples = int(samples_.size());
  if (m.samples == 0) return m;
  m.mean = double(sum) / m.samples;
  const double lowCount = kLowQuantile * m.samples;
  const double highCount = kHighQuantile * m.samples;
  std::uint32_t cumulative = 0;
  bool haveLow = false;
  for (int grey = 0; grey < 256; ++grey) {
    cumulative += histogram[std::size_t(grey)];
    if (!haveLow && cumulative >= lowCount) {
      m.low = grey;
      haveLow = true;
    }
    if (cumulative >= highCount) {
      m.high = grey;
      break;
    }
  }
  return m;
}

double ExposureController::wantedFactor(const Metering& m) const {
  // A black frame (lens cap, light off) gives no ratio: as bright as a step allows.
  const double toTarget = m.mean > 0.5 ? limits_.targetBrightness / m.mean : limits_.maxStep;
  // The whites: a clipped 98th percentile reads low, so the factor it gives is too weak, never
  // too strong; repeated, it still ends at or below the white level.
  const double toWhite = m.high > 0 ? limits_.whiteLevel / m.high : limits_.maxStep;
  const double factor =
      std::clamp(std::min(toTarget, toWhite), 1 / limits_.maxStep, limits_.maxStep);
  // Whites over their level: darker, whatever the mean (the targets' contrast comes first).
  if (m.high > limits_.whiteLevel) return factor;
  if (std::abs(m.mean - limits_.targetBrightness) <= limits_.tolerance) return 1;
  // The mean out of its band: towards the target, but no brighter than the whites allow; a
  // factor that small (the whites at their level) is no change.
  const double band = limits_.tolerance / limits_.targetBrightness;
  if (factor > 1 - band && factor < 1 + band) return 1;
  return factor;
}

ExposureSetting ExposureController::distribute(double factor, const Span& exposure,
                                               const Span& gain) const {
  ExposureSetting next = setting_;
  double left = factor;
  if (factor > 1) {
    // Brighter: exposure first (no added noise) up to its limit, then gain.
    next.exposureUs = std::clamp(setting_.exposureUs * left, exposure.min, exposure.max);
    left *= setting_.exposureUs / next.exposureUs;
    next.gain = std::clamp(setting_.gain * left, gain.min, gain.max);
  } else {
    // Darker: gain first (less noise), then exposure (less blur).
    next.gain = std::clamp(setting_.gain * left, gain.min, gain.max);
    left *= setting_.gain / next.gain;
    next.exposureUs = std::clamp(setting_.exposureUs * left, exposure.min, exposure.max);
  }
  return next;
}

bool ExposureController::haveControls(const ExposureRanges& ranges) {
  if (ranges.exposureUs.present || ranges.gain.present) return true;
  if (!toldNone_) {
    log_.write(LogLevel::kNotice,
               "exposure: the camera offers no exposure or gain control; left to the camera");
    toldNone_ = true;
  }
  return false;
}

void ExposureController::observe(const ImageView& frame) {
  if (!limits_.enabled) return;
  if (frame.width != region_.width || frame.height != region_.height) return;
  last_ = measure(frame);
  ++counters_.frames;
  ++framesSinceChange_;
  if (framesSinceChange_ < limits_.everyFrames) return;
  const ExposureRanges ranges = control_ != nullptr ? control_->exposureRanges() : ExposureRanges{};
  if (!haveControls(ranges)) return;

  // Each control's span: the configured limits within the device's range (a device unit other
  // than microseconds cannot take microsecond limits); an absent control stays at 1 so that
  // the factor goes all to the other.
  Span exposure{1, 1};
  if (ranges.exposureUs.present) {
    exposure = {ranges.exposureUs.min, ranges.exposureUs.max};
    if (!ranges.exposureInDeviceUnits) {
      exposure.min = std::clamp(limits_.minExposureUs, exposure.min, exposure.max);
      exposure.max = std::clamp(limits_.maxExposureUs, exposure.min, exposure.max);
    }
    exposure.min = std::max(exposure.min, 1.0);  // a zero exposure cannot be scaled back up
    exposure.max = std::max(exposure.max, exposure.min);
  }
  Span gain{1, 1};
  if (ranges.gain.present) {
    gain = {std::clamp(limits_.minGain, ranges.gain.min, ranges.gain.max),
            std::clamp(limits_.maxGain, ranges.gain.min, ranges.gain.max)};
    gain.min = std::max(gain.min, 1e-3);
    gain.max = std::max(gain.max, gain.min);
  }
  if (!started_) {
    // Take over from the device's value, brought within the limits, at once: from here on the
    // camera's own automatic exposure is off and the setting is ours.
    const double deviceExposure = ranges.exposureUs.present ? ranges.exposureUs.value : 1;
    const double deviceGain = ranges.gain.present ? ranges.gain.value : 1;
    setting_.exposureUs = std::clamp(deviceExposure, exposure.min, exposure.max);
    setting_.gain = std::clamp(deviceGain, gain.min, gain.max);
    started_ = true;
    framesSinceChange_ = 0;
    log_.printf(LogLevel::kNotice,
                "exposure: set by the firmware (exposure %g .. %g us, gain %g .. %g, target %g)",
                exposure.min, exposure.max, gain.min, gain.max, limits_.targetBrightness);
    send();
    return;
  }

  const double factor = wantedFactor(last_);
  if (factor == 1) return;
  const ExposureSetting next = distribute(factor, exposure, gain);
  const double achieved = (next.exposureUs * next.gain) / (setting_.exposureUs * setting_.gain);
  if (std::abs(achieved - 1) < 1e-6) return;  // at the limit already: nothing left to ask
  const int direction = achieved > 1 ? 1 : -1;
  if (lastDirection_ != 0 && direction != lastDirection_) ++counters_.directionChanges;
  lastDirection_ = direction;
  setting_ = next;
  framesSinceChange_ = 0;
  ++counters_.changes;
  send();
}

void ExposureController::send() {
  if (control_->setExposure(setting_)) {
    refusing_ = false;
    return;
  }
  ++counters_.refused;
  // Once per run of refusals: the driver's lastError() has the details.
  if (!refusing_)
    log_.printf(LogLevel::kWarning, "exposure: the camera refused exposure %g us, gain %g",
                setting_.exposureUs, setting_.gain);
  refusing_ = true;
}

}  // namespace syclop
