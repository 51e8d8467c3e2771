// PoseReport helpers.
#include "syclop/hal/pose_output.hpp"

#include <cmath>

namespace syclop {

double PoseReport::sigma(int i) const {
  const double variance = covariance(i, i);
  return variance >= 0 && std::isfinite(variance) ? std::sqrt(variance) : kNotAvailable;
}

}  // namespace syclop
