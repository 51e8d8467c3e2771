// NEON Hausdorff kernels (aarch64, where NEON is baseline): eight points per pair of registers.
#include <cstdint>

#include "hausdorff_ops.hpp"

#if defined(__aarch64__)

#include <arm_neon.h>

#define SYCLOP_HD_TARGET
#include "hausdorff_kernel.hpp"

namespace syclop {
namespace {

// vld2 splits eight interleaved points into x and y; the int16 differences (|d| <= 32767, see
// hausdorff.hpp) are squared with widening multiplies, so no step can overflow.
inline int16x8x2_t load8(const Point16* p) {
  return vld2q_s16(reinterpret_cast<const std::int16_t*>(p));
}

// Squared distances of eight points to q: points 0-3 in lo, 4-7 in hi.
inline void distSq8(int16x8x2_t points, int16x8_t qx, int16x8_t qy, int32x4_t* lo, int32x4_t* hi) {
  const int16x8_t dx = vsubq_s16(points.val[0], qx);
  const int16x8_t dy = vsubq_s16(points.val[1], qy);
  *lo =
      vmlal_s16(vmull_s16(vget_low_s16(dx), vget_low_s16(dx)), vget_low_s16(dy), vget_low_s16(dy));
  *hi = vmlal_high_s16(vmull_high_s16(dx, dx), dy, dy);
}

struct NeonOps {
  static std::uint64_t seenMask(const Point16* p, int n) {
    std::uint64_t mask = 0;
    for (int i = 0; i < n; ++i) mask |= std::uint64_t(isSeen(p[i])) << i;
    return mask;
  }

  static std::int32_t minSqWithin(const Point16* b, int nPadded, Point16 q, std::int32_t) {
    const int16x8_t qx = vdupq_n_s16(q.x);
    const int16x8_t qy = vdupq_n_s16(q.y);
    int32x4_t best = vdupq_n_s32(INT32_MAX);
    for (int j = 0; j < nPadded; j += 8) {
      int32x4_t lo, hi;
      distSq8(load8(b + j), qx, qy, &lo, &hi);
      best = vminq_s32(best, vminq_s32(lo, hi));
    }
    return vminvq_s32(best);
  }

  static void allMinSq(const Point16* lanes, int nPadded, const std::uint32_t* q, int nq,
                       std::int32_t* out) {
    for (int i = 0; i < nPadded; i += 8) {
      const int16x8x2_t points = load8(lanes + i);
      int32x4_t bestLo = vdupq_n_s32(INT32_MAX);
      int32x4_t bestHi = bestLo;
      for (int j = 0; j < nq; ++j) {
        const Point16 p = unpackPoint(q[j]);
        int32x4_t lo, hi;
        distSq8(points, vdupq_n_s16(p.x), vdupq_n_s16(p.y), &lo, &hi);
        bestLo = vminq_s32(bestLo, lo);
        bestHi = vminq_s32(bestHi, hi);
      }
      vst1q_s32(out + i, bestLo);
      vst1q_s32(out + i + 4, bestHi);
    }
  }
};

constexpr detail::HausdorffOps kNeonOps{HausdorffIsa::kNeon, &partialDirectedKernel<NeonOps>,
                                        &scanKernel<NeonOps>};

}  // namespace

const detail::HausdorffOps* detail::hausdorffOpsNeon() {
  return &kNeonOps;
}

}  // namespace syclop

#else

const syclop::detail::HausdorffOps* syclop::detail::hausdorffOpsNeon() {
  return nullptr;
}

#endif
