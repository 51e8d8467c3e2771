// FrameLocalizer result helpers.
#include "syclop/hal/frame_localizer.hpp"

#include <cmath>

namespace syclop {

double FrameLocalization::sigma(int i) const {
  const double v = covariance(i, i);
  return v >= 0 && std::isfinite(v) ? std::sqrt(v) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace syclop
