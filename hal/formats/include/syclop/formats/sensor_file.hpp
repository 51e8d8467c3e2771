// The sensor file (TOML): [camera] au av u0 v0 k1 width height, [extrinsics] rx ry tx ty tz
// (degrees, mm), [mirror] R H (mm). Angles become radians in SensorParams.
#pragma once

#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Reads and validates a sensor file. Every key is required and no other key is allowed; the
// error names the file, the line, the key and the offending value. Besides the model's checks
// (validateSensorParams), au av u0 v0 must be within +-1e6 px, k1 within +-1 (1/px^2), and tx ty
// tz R H within +-10000 mm.
Result<SensorParams<double>> loadSensorFile(const std::string& path);

// Parses sensor-file text; `name` stands for the file in error messages.
Result<SensorParams<double>> parseSensorFile(const std::string& text, const std::string& name);

// The sensor-file text for a parameter set (full precision, round-trips through parse).
std::string formatSensorFile(const SensorParams<double>& p, const std::string& comment = "");

// Writes a sensor file atomically (temporary file + rename): an existing file is never left
// half-written.
Status writeSensorFile(const std::string& path, const SensorParams<double>& p,
                       const std::string& comment = "");

}  // namespace syclop
