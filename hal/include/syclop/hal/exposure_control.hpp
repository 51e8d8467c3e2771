// A camera's exposure time and gain as the firmware sets them: what the device offers and the
// setting asked for. The drivers only apply values; app/syclopd/exposure_controller decides them.
#pragma once

namespace syclop {

// One control of the device. `present` false: the device has no such control (the values are
// then meaningless). `value` is what the device had when it was opened (its current or default
// value), the controller's starting point.
struct ControlRange {
  bool present = false;
  double min = 0;
  double max = 0;
  double value = 0;
};

struct ExposureRanges {
  // Exposure time, microseconds. A V4L2 device with only V4L2_CID_EXPOSURE (no
  // exposure_absolute) counts in a unit of its own (often sensor lines): `exposureInDeviceUnits`
  // says so, and limits given in microseconds cannot be applied to it.
  ControlRange exposureUs;
  bool exposureInDeviceUnits = false;
  // Analogue gain: libcamera's multiplier (1 = unity); V4L2's gain in the driver's own unit.
  // Brightness grows with it, not necessarily in proportion.
  ControlRange gain;
};

struct ExposureSetting {
  double exposureUs = 0;  // microseconds (or the device's unit, see ExposureRanges)
  double gain = 0;
};

// Contract: no allocation, no blocking beyond the device's own ioctl; a setting takes effect on a
// later frame (the pipeline's latency, typically 1..3 frames), and the camera's automatic
// exposure and gain are off from the first setExposure() on. The setting is kept and applied
// again when the device is reopened after a fault.
class ExposureControl {
 public:
  virtual ~ExposureControl() = default;

  // What the device offers now; both absent before the device was first opened.
  virtual ExposureRanges exposureRanges() const = 0;
  // Asks for `setting`, each control clamped to its range; a control the device lacks is left
  // alone. False when the device refused (the reason in the source's lastError()).
  virtual bool setExposure(const ExposureSetting& setting) = 0;
};

}  // namespace syclop
