// Shared test inputs for the model tests: sensors, random poses and points the sensor sees.
#pragma once

#include <random>

#include "syclop/algo/exact_model.hpp"

namespace syclop::test {

// The paper's sensor (SPEC §2).
SensorParams<double> paperSensor();

// The same sensor with the camera centre on the cone axis and untilted.
SensorParams<double> alignedSensor();

// A pose over the paper's floor: x 500..3000, y 300..1700, z 400..600 mm, |rx|, |ry| <= 3 deg.
Pose<double> randomPose(std::mt19937& rng);

// A world point that the mirror shows from `pose`: a random pixel of the mirror disc, ray-traced
// exactly and carried `minDist`..`maxDist` mm along the reflected ray.
Vec3<double> randomSeenPoint(const SensorModel<double>& m, const PoseTransform<double>& pose,
                             std::mt19937& rng, double minDist = 300, double maxDist = 3000);

}  // namespace syclop::test
