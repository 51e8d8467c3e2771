// Physical validity of sensor parameters: what a sensor file may not claim.
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

std::optional<SensorParamError> validateSensorParams(const SensorParams<double>& p) {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (p.width < 16 || p.width > 16384) return SensorParamError{"camera.width", "must be 16..16384"};
  if (p.height < 16 || p.height > 16384)
    return SensorParamError{"camera.height", "must be 16..16384"};
  if (!finite(p.au) || p.au <= 0) return SensorParamError{"camera.au", "must be finite and > 0"};
  if (!finite(p.av) || p.av <= 0) return SensorParamError{"camera.av", "must be finite and > 0"};
  if (!finite(p.u0) || p.u0 < 0 || p.u0 > p.width - 1)
    return SensorParamError{"camera.u0", "must lie inside the image (0..width-1)"};
  if (!finite(p.v0) || p.v0 < 0 || p.v0 > p.height - 1)
    return SensorParamError{"camera.v0", "must lie inside the image (0..height-1)"};
  if (!finite(p.k1)) return SensorParamError{"camera.k1", "must be finite"};
  // The distortion must stay invertible out to the farthest corner: 1 + 3 k1 r^2 > 0.
  const double du = std::max(p.u0, p.width - 1 - p.u0);
  const double dv = std::max(p.v0, p.height - 1 - p.v0);
  if (1 + 3 * p.k1 * (du * du + dv * dv) <= 0)
    return SensorParamError{"camera.k1", "folds the image (1 + 3 k1 r^2 <= 0 inside the frame)"};
  const double maxTilt = degToRad(30.0);
  if (!finite(p.crx) || std::abs(p.crx) > maxTilt)
    return SensorParamError{"extrinsics.rx", "must be finite and within +-30 degrees"};
  if (!finite(p.cry) || std::abs(p.cry) > maxTilt)
    return SensorParamError{"extrinsics.ry", "must be finite and within +-30 degrees"};
  if (!finite(p.ct.x())) return SensorParamError{"extrinsics.tx", "must be finite"};
  if (!finite(p.ct.y())) return SensorParamError{"extrinsics.ty", "must be finite"};
  if (!finite(p.ct.z()) || p.ct.z() <= 0)
    return SensorParamError{"extrinsics.tz", "must be finite and > 0 (mirror above the camera)"};
  if (!finite(p.mirrorRadius) || p.mirrorRadius <= 0)
    return SensorParamError{"mirror.R", "must be finite and > 0"};
  if (!finite(p.mirrorHeight) || p.mirrorHeight <= 0)
    return SensorParamError{"mirror.H", "must be finite and > 0"};
  if (SensorModel<double>(p).camDepth() <= 0)
    return SensorParamError{"extrinsics.tz", "puts the camera centre above the apex"};
  return std::nullopt;
}

}  // namespace syclop
