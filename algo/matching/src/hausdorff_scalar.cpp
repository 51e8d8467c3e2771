// Portable Hausdorff kernels: plain int32 loops, always available, the reference the SIMD ones
// must match bit for bit.
#include <algorithm>
#include <cstdint>

#include "hausdorff_ops.hpp"

#define SYCLOP_HD_TARGET
#include "hausdorff_kernel.hpp"

namespace syclop {
namespace {

inline std::int32_t distSq(Point16 a, Point16 b) {
  const std::int32_t dx = std::int32_t(a.x) - b.x;
  const std::int32_t dy = std::int32_t(a.y) - b.y;
  return dx * dx + dy * dy;
}

struct ScalarOps {
  static std::uint64_t seenMask(const Point16* p, int n) {
    std::uint64_t mask = 0;
    for (int i = 0; i < n; ++i) mask |= std::uint64_t(isSeen(p[i])) << i;
    return mask;
  }

  static std::int32_t minSqWithin(const Point16* b, int nPadded, Point16 q, std::int32_t) {
    std::int32_t best = INT32_MAX;
    for (int j = 0; j < nPadded; ++j) best = std::min(best, distSq(b[j], q));
    return best;
  }

  static void allMinSq(const Point16* lanes, int nPadded, const std::uint32_t* q, int nq,
                       std::int32_t* out) {
    for (int i = 0; i < nPadded; ++i) {
      std::int32_t best = INT32_MAX;
      for (int j = 0; j < nq; ++j) {
        best = std::min(best, distSq(lanes[i], unpackPoint(q[j])));
      }
      out[i] = best;
    }
  }
};

constexpr detail::HausdorffOps kScalarOps{HausdorffIsa::kScalar, &partialDirectedKernel<ScalarOps>,
                                          &scanKernel<ScalarOps>};

}  // namespace

const detail::HausdorffOps* detail::hausdorffOpsScalar() {
  return &kScalarOps;
}

}  // namespace syclop
