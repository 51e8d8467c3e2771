// FrameLocalizer result helpers and the stand-in used while no engine is linked.
#include "syclop/hal/frame_localizer.hpp"

#include <cmath>

namespace syclop {

double FrameLocalization::sigma(int i) const {
  const double v = covariance(i, i);
  return v >= 0 && std::isfinite(v) ? std::sqrt(v) : std::numeric_limits<double>::quiet_NaN();
}

FrameLocalization NullFrameLocalizer::localize(const ImageView& frame, const PoseHint*) {
  FrameLocalization r;
  r.valid = false;
  r.reason = frame.width == width_ && frame.height == height_ ? can::Reason::kInternalError
                                                              : can::Reason::kCorruptFrame;
  return r;
}

}  // namespace syclop
