// AVX2 Hausdorff kernels (x86-64, chosen at run time): eight points per 256-bit register.
#include <cstdint>

#include "hausdorff_ops.hpp"

#if defined(__x86_64__)

#include <immintrin.h>

#define SYCLOP_HD_TARGET __attribute__((target("avx2")))
#include "hausdorff_kernel.hpp"

namespace syclop {
namespace {

SYCLOP_HD_TARGET inline __m256i load8(const Point16* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// Eight squared distances: one int16 subtract gives (dx, dy) per 32-bit lane, pmaddwd sums their
// squares into int32. Safe because |dx|, |dy| <= 32767 (see the bounds in hausdorff.hpp).
SYCLOP_HD_TARGET inline __m256i distSq8(__m256i points, __m256i q) {
  const __m256i d = _mm256_sub_epi16(points, q);
  return _mm256_madd_epi16(d, d);
}

SYCLOP_HD_TARGET inline std::int32_t horizontalMin(__m256i v) {
  __m128i m = _mm_min_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  m = _mm_min_epi32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
  m = _mm_min_epi32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm_cvtsi128_si32(m);
}

struct Avx2Ops {
  SYCLOP_HD_TARGET static std::uint64_t seenMask(const Point16* p, int n) {
    std::uint64_t mask = 0;
    for (int i = 0; i < n; i += 8) {
      // x is the low half of each lane: shift its sign bit to bit 31 for movmskps.
      const __m256 signs = _mm256_castsi256_ps(_mm256_slli_epi32(load8(p + i), 16));
      mask |= std::uint64_t(~_mm256_movemask_ps(signs) & 0xff) << i;
    }
    return mask & lowSlots(n);
  }

  SYCLOP_HD_TARGET static std::int32_t minSqWithin(const Point16* b, int nPadded, Point16 q,
                                                   std::int32_t boundSq) {
    const __m256i qq = _mm256_set1_epi32(int(packPoint(q)));
    __m256i best = _mm256_set1_epi32(INT32_MAX);
    for (int j = 0; j < nPadded; j += 8) best = _mm256_min_epi32(best, distSq8(load8(b + j), qq));
    // Most points of a wrong entry have no neighbour within the bound: one compare settles them
    // without the horizontal minimum.
    const __m256i within = _mm256_cmpgt_epi32(_mm256_set1_epi32(boundSq + 1), best);
    if (_mm256_movemask_epi8(within) == 0) return kNoMatchSq;
    return horizontalMin(best);
  }

  SYCLOP_HD_TARGET static void allMinSq(const Point16* lanes, int nPadded, const std::uint32_t* q,
                                        int nq, std::int32_t* out) {
    int i = 0;
    // Two blocks per pass share each broadcast of a model point.
    for (; i + 16 <= nPadded; i += 16) {
      const __m256i p0 = load8(lanes + i);
      const __m256i p1 = load8(lanes + i + 8);
      __m256i best0 = _mm256_set1_epi32(INT32_MAX);
      __m256i best1 = best0;
      for (int j = 0; j < nq; ++j) {
        const __m256i qq = _mm256_set1_epi32(int(q[j]));
        best0 = _mm256_min_epi32(best0, distSq8(p0, qq));
        best1 = _mm256_min_epi32(best1, distSq8(p1, qq));
      }
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), best0);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i + 8), best1);
    }
    for (; i < nPadded; i += 8) {
      const __m256i p0 = load8(lanes + i);
      __m256i best0 = _mm256_set1_epi32(INT32_MAX);
      for (int j = 0; j < nq; ++j) {
        best0 = _mm256_min_epi32(best0, distSq8(p0, _mm256_set1_epi32(int(q[j]))));
      }
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), best0);
    }
  }
};

constexpr detail::HausdorffOps kAvx2Ops{HausdorffIsa::kAvx2, &partialDirectedKernel<Avx2Ops>,
                                        &scanKernel<Avx2Ops>};

}  // namespace

// The avx2 target also lets the compiler use popcnt (every AVX2 CPU has it; checked anyway).
const detail::HausdorffOps* detail::hausdorffOpsAvx2() {
  const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  return ok ? &kAvx2Ops : nullptr;
}

}  // namespace syclop

#else

const syclop::detail::HausdorffOps* syclop::detail::hausdorffOpsAvx2() {
  return nullptr;
}

#endif
