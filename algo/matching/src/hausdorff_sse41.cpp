// SSE4.1 Hausdorff kernels (x86-64, chosen at run time): four points per 128-bit register.
#include <cstdint>

#include "hausdorff_ops.hpp"

#if defined(__x86_64__)

#include <immintrin.h>

#define SYCLOP_HD_TARGET __attribute__((target("sse4.1")))
#include "hausdorff_kernel.hpp"

namespace syclop {
namespace {

SYCLOP_HD_TARGET inline __m128i load4(const Point16* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

// Four squared distances: (dx, dy) per 32-bit lane from one int16 subtract, pmaddwd sums the
// squares; |dx|, |dy| <= 32767 (hausdorff.hpp). pminsd is what needs SSE4.1.
SYCLOP_HD_TARGET inline __m128i distSq4(__m128i points, __m128i q) {
  const __m128i d = _mm_sub_epi16(points, q);
  return _mm_madd_epi16(d, d);
}

SYCLOP_HD_TARGET inline std::int32_t horizontalMin(__m128i m) {
  m = _mm_min_epi32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
  m = _mm_min_epi32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm_cvtsi128_si32(m);
}

struct Sse41Ops {
  SYCLOP_HD_TARGET static std::uint64_t seenMask(const Point16* p, int n) {
    std::uint64_t mask = 0;
    for (int i = 0; i < n; i += 4) {
      const __m128 signs = _mm_castsi128_ps(_mm_slli_epi32(load4(p + i), 16));
      mask |= std::uint64_t(~_mm_movemask_ps(signs) & 0xf) << i;
    }
    return mask & lowSlots(n);
  }

  SYCLOP_HD_TARGET static std::int32_t minSqWithin(const Point16* b, int nPadded, Point16 q,
                                                   std::int32_t boundSq) {
    const __m128i qq = _mm_set1_epi32(int(packPoint(q)));
    __m128i best0 = _mm_set1_epi32(INT32_MAX);
    __m128i best1 = best0;
    for (int j = 0; j < nPadded; j += 8) {
      best0 = _mm_min_epi32(best0, distSq4(load4(b + j), qq));
      best1 = _mm_min_epi32(best1, distSq4(load4(b + j + 4), qq));
    }
    const __m128i best = _mm_min_epi32(best0, best1);
    // Most points of a wrong entry have no neighbour within the bound: one compare settles them
    // without the horizontal minimum.
    if (_mm_movemask_epi8(_mm_cmpgt_epi32(_mm_set1_epi32(boundSq + 1), best)) == 0) {
      return kNoMatchSq;
    }
    return horizontalMin(best);
  }

  SYCLOP_HD_TARGET static void allMinSq(const Point16* lanes, int nPadded, const std::uint32_t* q,
                                        int nq, std::int32_t* out) {
    for (int i = 0; i < nPadded; i += 8) {
      const __m128i p0 = load4(lanes + i);
      const __m128i p1 = load4(lanes + i + 4);
      __m128i best0 = _mm_set1_epi32(INT32_MAX);
      __m128i best1 = best0;
      for (int j = 0; j < nq; ++j) {
        const __m128i qq = _mm_set1_epi32(int(q[j]));
        best0 = _mm_min_epi32(best0, distSq4(p0, qq));
        best1 = _mm_min_epi32(best1, distSq4(p1, qq));
      }
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), best0);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i + 4), best1);
    }
  }
};

constexpr detail::HausdorffOps kSse41Ops{HausdorffIsa::kSse41, &partialDirectedKernel<Sse41Ops>,
                                         &scanKernel<Sse41Ops>};

}  // namespace

const detail::HausdorffOps* detail::hausdorffOpsSse41() {
  return __builtin_cpu_supports("sse4.1") ? &kSse41Ops : nullptr;
}

}  // namespace syclop

#else

const syclop::detail::HausdorffOps* syclop::detail::hausdorffOpsSse41() {
  return nullptr;
}

#endif
