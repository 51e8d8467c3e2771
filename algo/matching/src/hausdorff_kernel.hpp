// The instruction-set-independent half of the Hausdorff kernels: ranking, early exit, the scan.
//
// Each hausdorff_<isa>.cpp defines SYCLOP_HD_TARGET (its __attribute__((target))) and a struct
// of primitives, then includes this file and instantiates the templates with it. Everything here
// has internal linkage on purpose: each file gets its own copy compiled for its instruction set,
// and no AVX2 copy can be merged by the linker into code that runs on a CPU without AVX2. The
// attribute goes on these functions only, never on the standard templates they call.
//
// Primitives (struct Ops, static functions):
//   uint64_t seenMask(const Point16* p, int n)   bit i set when slot i < n is seen; may read up
//                                                to paddedSize(n)
//   int32_t minSqWithin(const Point16* b, int nPadded, Point16 q, int32_t boundSq)
//                                                m = min over all nPadded slots of |b_j - q|^2
//                                                (not-seen slots are > kMaxDistSq by
//                                                construction) when m <= boundSq, else any value
//                                                > boundSq; boundSq <= kMaxDistSq
//   void allMinSq(const Point16* lanes, int nPadded, const uint32_t* q, int nq, int32_t* out)
//                                                out[i] = min over q of |lanes_i - q|^2, q packed
//                                                as by packPoint, nq >= 1
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>

#include "syclop/algo/matching/hausdorff.hpp"

#ifndef SYCLOP_HD_TARGET
#error "define SYCLOP_HD_TARGET before including hausdorff_kernel.hpp"
#endif

namespace syclop {
namespace {

// A point as the 32-bit word it is in memory (x in the low half on little-endian targets), so a
// SIMD broadcast of it lines up with loaded blocks.
inline std::uint32_t packPoint(Point16 p) {
  return std::bit_cast<std::uint32_t>(p);
}
inline Point16 unpackPoint(std::uint32_t w) {
  return std::bit_cast<Point16>(w);
}

inline std::uint64_t lowSlots(int n) {
  return n >= 64 ? ~std::uint64_t(0) : (1ull << n) - 1;
}

// The K-th smallest (1-based) of v[0, n), 1 <= k <= n; reorders v. The value is unique, so the
// result does not depend on the selection algorithm.
SYCLOP_HD_TARGET inline std::int32_t kthSmallest(std::int32_t* v, int n, int k) {
  std::nth_element(v, v + (k - 1), v + n);
  return v[k - 1];
}

// h_K(a -> b) over the seen slots aMask of a, 1 <= k <= popcount(aMask), b padded.
// Early exit: once more than (seen - k) points of a have their nearest distance above the bound,
// the K-th smallest is above it too. Distances at or below the bound are kept exactly; the K-th
// smallest is among them whenever the exit was not taken.
// A b without any seen point needs no test of its own: every distance is then above
// kMaxDistSq, hence above the bound, and seen - k < seen exits are allowed.
// kBlocks > 0 fixes bPadded = kBlocks * kPointPad at compile time (the scan does, once per
// frame): the compiler then unrolls the primitive's loop and keeps b in registers across the
// points of a.
template <class Ops, int kBlocks = 0>
SYCLOP_HD_TARGET std::int32_t rankedDirected(const Point16* a, std::uint64_t aMask, int k,
                                             const Point16* b, int bPadded, std::int32_t boundSq) {
  if constexpr (kBlocks > 0) bPadded = kBlocks * kPointPad;
  boundSq = std::min(boundSq, kMaxDistSq);
  const int allowed = std::popcount(aMask) - k;
  int exceeded = 0;
  int kept = 0;
  std::int32_t keptSq[kMaxSetPoints];
  std::int32_t largestKept = -1;
  while (aMask != 0) {
    const int i = std::countr_zero(aMask);
    aMask &= aMask - 1;
    const std::int32_t m = Ops::minSqWithin(b, bPadded, a[i], boundSq);
    if (m > boundSq) {
      if (++exceeded > allowed) return kNoMatchSq;
      continue;
    }
    keptSq[kept++] = m;
    largestKept = std::max(largestKept, m);
  }
  // Here 1 <= k <= kept always; testing it shows the compiler that keptSq is filled that far.
  // The plain directed distance (k == kept) needs no selection.
  if (k < 1 || k > kept) return kNoMatchSq;
  return k == kept ? largestKept : kthSmallest(keptSq, kept, k);
}

template <class Ops>
SYCLOP_HD_TARGET std::int32_t partialDirectedKernel(const PointSet16& a, const PointSet16& b, int k,
                                                    std::int32_t boundSq) {
  const std::uint64_t aMask = Ops::seenMask(a.p, a.n);
  const int seen = std::popcount(aMask);
  if (k == kRankAll) {
    if (seen == 0) return boundSq >= 0 ? 0 : kNoMatchSq;  // max over no point
    k = seen;
  }
  if (k > seen) return kNoMatchSq;
  const int bPadded = paddedSize(b.n);
  static_assert(kMaxSetPoints == 8 * kPointPad);
  switch (bPadded / kPointPad) {
    case 1:
      return rankedDirected<Ops, 1>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 2:
      return rankedDirected<Ops, 2>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 3:
      return rankedDirected<Ops, 3>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 4:
      return rankedDirected<Ops, 4>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 5:
      return rankedDirected<Ops, 5>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 6:
      return rankedDirected<Ops, 6>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 7:
      return rankedDirected<Ops, 7>(a.p, aMask, k, b.p, bPadded, boundSq);
    case 8:
      return rankedDirected<Ops, 8>(a.p, aMask, k, b.p, bPadded, boundSq);
    default:  // b.n == 0
      return rankedDirected<Ops>(a.p, aMask, k, b.p, bPadded, boundSq);
  }
}

// h_K(image -> entry), computed the other way round: the image points sit in SIMD lanes and each
// seen model point is broadcast against them, so no horizontal minimum is needed per image point.
// There is no early exit inside (the many clutter points make it rare), only on the count.
// Not-seen image lanes end above kMaxDistSq, after every seen one, so ranking all lanes gives
// the K-th smallest of the seen ones. 1 <= k <= seen image points, nq >= 1.
template <class Ops>
SYCLOP_HD_TARGET std::int32_t rankedReverse(const Point16* image, int imagePadded, int seenImage,
                                            int k, const std::uint32_t* model, int nModel,
                                            std::int32_t boundSq) {
  alignas(64) std::int32_t minsSq[kMaxSetPoints];
  Ops::allMinSq(image, imagePadded, model, nModel, minsSq);
  const std::int32_t limit = std::min(boundSq, kMaxDistSq);
  int within = 0;
  std::int32_t largestWithin = -1;
  // The K-th smallest is within the limit when it is within at all: only those are ranked
  // (a third of the lanes, typically, with the clutter of a building's frames).
  alignas(64) std::int32_t withinSq[kMaxSetPoints];
  for (int i = 0; i < imagePadded; ++i) {
    const bool in = minsSq[i] <= limit;
    withinSq[within] = minsSq[i];
    within += in;
    largestWithin = std::max(largestWithin, in ? minsSq[i] : -1);
  }
  if (within < k) return kNoMatchSq;
  // Every seen point within, or just k: the largest of them.
  if (k == seenImage || k == within) return largestWithin;
  return kthSmallest(withinSq, within, k);
}

// Keeps out->best sorted by score; the caller has checked that `scoreSq` gets in. A later entry
// goes after equal scores, as in a stable sort of the base by score.
inline void insertBest(ScanResult* out, std::int32_t entry, std::int32_t scoreSq) {
  int pos = out->count < kScanBest ? out->count++ : kScanBest - 1;
  while (pos > 0 && out->best[pos - 1].scoreSq > scoreSq) {
    out->best[pos] = out->best[pos - 1];
    --pos;
  }
  out->best[pos] = {entry, scoreSq};
}

// The scan for an image of kBlocks * kPointPad slots, seenImage >= 1 of them seen, and a valid
// imageRank.
template <class Ops, int kBlocks>
SYCLOP_HD_TARGET ScanResult scanBlocks(std::span<const BaseEntry16> base, const PointSet16& image,
                                       int seenImage, int imageRank, const ScanParams& params) {
  ScanResult out;
  constexpr int imagePadded = kBlocks * kPointPad;
  // An entry is reported when it scores <= bound: the caller's limit while the list fills,
  // then strictly below the worst kept score (a tie with it loses to the earlier entry).
  std::int32_t boundSq = std::min(params.maxScoreSq, kMaxDistSq);
  if (boundSq < 0) return out;
  const int count = int(base.size());
  for (int e = 0; e < count; ++e) {
    const Point16* model = base[e].p.data();
    std::uint64_t mask = Ops::seenMask(model, kEntryPoints);
    const int seenModel = std::popcount(mask);
    const int modelRank = params.modelRank == kRankAll ? seenModel : params.modelRank;
    if (seenModel == 0 || modelRank > seenModel) continue;

    const std::int32_t forwardSq =
        rankedDirected<Ops, kBlocks>(model, mask, modelRank, image.p, imagePadded, boundSq);
    if (forwardSq == kNoMatchSq) continue;

    std::uint32_t packed[kEntryPoints];
    int nPacked = 0;
    for (; mask != 0; mask &= mask - 1) {
      packed[nPacked++] = packPoint(model[std::countr_zero(mask)]);
    }
    const std::int32_t reverseSq =
        rankedReverse<Ops>(image.p, imagePadded, seenImage, imageRank, packed, nPacked, boundSq);
    if (reverseSq == kNoMatchSq) continue;

    insertBest(&out, e, std::max(forwardSq, reverseSq));
    if (out.count == kScanBest) boundSq = out.best[kScanBest - 1].scoreSq - 1;
  }
  return out;
}

template <class Ops>
SYCLOP_HD_TARGET ScanResult scanKernel(std::span<const BaseEntry16> base, const PointSet16& image,
                                       const ScanParams& params) {
  const int seenImage = std::popcount(Ops::seenMask(image.p, image.n));
  const int imageRank = params.imageRank == kRankAll ? seenImage : params.imageRank;
  if (seenImage == 0 || imageRank < 1 || imageRank > seenImage || params.modelRank < 0) {
    return {};
  }
  switch (paddedSize(image.n) / kPointPad) {
    case 1:
      return scanBlocks<Ops, 1>(base, image, seenImage, imageRank, params);
    case 2:
      return scanBlocks<Ops, 2>(base, image, seenImage, imageRank, params);
    case 3:
      return scanBlocks<Ops, 3>(base, image, seenImage, imageRank, params);
    case 4:
      return scanBlocks<Ops, 4>(base, image, seenImage, imageRank, params);
    case 5:
      return scanBlocks<Ops, 5>(base, image, seenImage, imageRank, params);
    case 6:
      return scanBlocks<Ops, 6>(base, image, seenImage, imageRank, params);
    case 7:
      return scanBlocks<Ops, 7>(base, image, seenImage, imageRank, params);
    default:
      return scanBlocks<Ops, 8>(base, image, seenImage, imageRank, params);
  }
}

}  // namespace
}  // namespace syclop
