// PoseReport helpers.
#include "syclop/hal/pose_output.hpp"

#include <cmath>

namespace syclop {

const char* poseSourceName(PoseSource source) {
  switch (source) {
    case PoseSource::kGlobal:
      return "global";
    case PoseSource::kTracked:
      return "tracked";
    case PoseSource::kRelocalized:
      return "relocalized";
  }
  return "?";
}

double PoseReport::sigma(int i) const {
  const double variance = covariance(i, i);
  return variance >= 0 && std::isfinite(variance) ? std::sqrt(variance) : kNotAvailable;
}

}  // namespace syclop
