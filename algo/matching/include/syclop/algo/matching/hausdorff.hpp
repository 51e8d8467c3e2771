// Integer Hausdorff matching of the extracted points against image-base entries (SPEC §7).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

namespace syclop {

// Fixed point. Every coordinate here is Q12.4 pixels (int16, 4 fractional bits): q = round(16 u)
// in the image frame of SPEC §2 (u right, v down). Seen points lie in [0, kCoordMax], i.e.
// 0 .. 1023.94 px: any image up to 1024 px wide and high, e.g. 768 x 576. A slot that holds no
// point holds kNotSeen, far outside that square. These bounds are what let the SIMD kernels
// subtract in int16 and square in int32 without overflow:
//   seen - seen:     |d| <= 16383, d2 = dx^2 + dy^2 <= kMaxDistSq = 2 * 16383^2 = 536 805 378;
//   seen - not-seen: 16384 <= |d| <= 32767 per axis, so d2 >= 2 * 16384^2 > kMaxDistSq (a
//                    not-seen slot is never the nearest of a seen point) and d2 <= 2 * 32767^2
//                    < 2^31 (no int32 wrap, and never the -32768 pair that breaks pmaddwd).
// Squared distances are in (1/16 px)^2 = 1/256 px^2; no square root is ever taken.
inline constexpr int kFixedBits = 4;
inline constexpr int kFixedOne = 1 << kFixedBits;  // units per pixel
inline constexpr std::int16_t kCoordMax = 16383;
inline constexpr std::int16_t kNotSeenCoord = -16384;
inline constexpr std::int32_t kMaxDistSq = 2 * 16383 * 16383;
inline constexpr std::int32_t kNoMatchSq = INT32_MAX;  // "no score": worse than any distance

// Point sets are padded with kNotSeen to a multiple of kPointPad slots so that the SIMD kernels
// read whole 8-point blocks and need no tail code. A set holds at most kMaxSetPoints slots.
inline constexpr int kPointPad = 8;
inline constexpr int kMaxSetPoints = 64;
inline constexpr int kEntryPoints = 16;  // landmark slots per base entry (12 used by SPEC §7)

// One point, x then y: a point is one 32-bit word, so a single int16 subtract and one
// multiply-add (pmaddwd) give eight squared distances at once.
struct Point16 {
  std::int16_t x = kNotSeenCoord;
  std::int16_t y = kNotSeenCoord;
};
static_assert(sizeof(Point16) == 4);
inline constexpr Point16 kNotSeen{kNotSeenCoord, kNotSeenCoord};

constexpr bool isSeen(Point16 p) {
  return p.x >= 0;
}
constexpr int paddedSize(int n) {
  return (n + kPointPad - 1) / kPointPad * kPointPad;
}

// Pixels (double, SPEC §2) to Q12.4, rounding to nearest. Returns false, and stores kNotSeen,
// for a point outside [0, kCoordMax] on either axis or not finite: this is where the bound
// above is enforced, so every point should come in through here (or be checked by isValid).
bool quantizePoint(double u, double v, Point16* out);
constexpr double toPixels(std::int16_t q) {
  return double(q) / kFixedOne;
}
// A distance in pixels as a squared fixed-point distance (rounded; for thresholds), and back.
std::int32_t pixelsToDistSq(double px);
double distSqToPixels(std::int32_t distSq);

// A borrowed set of points: slots [0, n) are points or kNotSeen; slots [n, paddedSize(n)) must
// be readable and hold kNotSeen. 0 <= n <= kMaxSetPoints. Breaking these rules is a bug: it is
// asserted in debug builds, and a bad size gives kNoMatchSq (or an empty scan) in release.
struct PointSet16 {
  const Point16* p = nullptr;
  int n = 0;
};
// True when every slot, padding included, is a seen point in range or exactly kNotSeen.
bool isValid(const PointSet16& set);

// One image-base entry: the projections of the landmarks, slot i = landmark i, kNotSeen where
// the landmark is not seen from that pose. One cache line; a base is a contiguous array of them.
struct alignas(64) BaseEntry16 {
  std::array<Point16, kEntryPoints> p{};  // all kNotSeen

  PointSet16 view() const { return {p.data(), kEntryPoints}; }
};
static_assert(sizeof(BaseEntry16) == 64);
// Check a base once when it is loaded; the scan trusts it.
bool isValid(const BaseEntry16& entry);

// The extracted points of one frame, owned, padded, aligned; filled per frame with no heap.
class ImagePoints {
 public:
  // Appends a point, in pixels or already in Q12.4. A point outside [0, kCoordMax] still takes
  // a slot, as kNotSeen, so that slot indices stay the caller's indices; push returns false
  // for it, and when the set is full (kMaxSetPoints; nothing appended).
  bool push(double u, double v);
  bool push(Point16 q);
  void clear();

  int size() const { return n_; }
  const Point16& operator[](int i) const { return p_[i]; }
  PointSet16 view() const { return {p_.data(), n_}; }

 private:
  alignas(32) std::array<Point16, kMaxSetPoints> p_{};
  int n_ = 0;
};

// Ranks. k >= 1 selects the K-th smallest (Huttenlocher's partial distance) of the per-point
// nearest distances over the seen points of the first set; kRankAll takes them all, i.e. the
// largest (the plain directed distance). A rank above the number of seen points, or below 0,
// gives kNoMatchSq: too few points to be matched.
inline constexpr int kRankAll = 0;

// The image-base scan: score(entry) = max(h_K(entry -> image, modelRank),
// h_K(image -> entry, imageRank)). The first rank tolerates missed landmarks (e.g. 9 of 12;
// an entry seeing fewer landmarks than that is skipped), the second clutter among the
// extracted points (e.g. the number of them expected to be landmarks). The early exit is
// against the kScanBest-th best score so far, or maxScoreSq until kScanBest entries are in.
struct ScanParams {
  int modelRank = kRankAll;
  int imageRank = kRankAll;
  std::int32_t maxScoreSq = kMaxDistSq;  // entries scoring above it are not reported
};
inline constexpr int kScanBest = 8;
struct EntryScore {
  std::int32_t entry = -1;  // index into the base
  std::int32_t scoreSq = kNoMatchSq;
};
// best[0, count): ascending score, equal scores in base order (what a stable sort gives).
struct ScanResult {
  int count = 0;
  std::array<EntryScore, kScanBest> best{};
};

enum class HausdorffIsa { kScalar, kSse41, kAvx2, kNeon };
const char* isaName(HausdorffIsa isa);

namespace detail {
struct HausdorffOps;
}

// The kernels of one instruction set. All of them return bit-identical results.
// Bounds: every distance function returns the exact squared distance when it is <= boundSq and
// kNoMatchSq otherwise; it stops as soon as the result is known to exceed boundSq (pass the
// best score so far). Empty sets: h(empty, B) = 0; h(A, empty) = kNoMatchSq for A not empty.
// Per frame, in the localizer:
//   ImagePoints frame;  // frame.push(u, v) for each extracted point
//   const ScanResult r = HausdorffKernel::best().scan(base, frame.view(),
//                                                     {9, 8, pixelsToDistSq(10.0)});
//   matchModelPoints(base[r.best[0].entry].view(), frame.view(), matches);  // if r.count > 0
class HausdorffKernel {
 public:
  // nullopt when the instruction set is not compiled for this architecture or this CPU lacks it.
  static std::optional<HausdorffKernel> create(HausdorffIsa isa);
  // The widest instruction set this CPU runs, chosen once on first use.
  static const HausdorffKernel& best();

  HausdorffIsa isa() const;

  // h(a, b) = max over seen a of min over seen b of |a - b|^2.
  std::int32_t directedSq(const PointSet16& a, const PointSet16& b,
                          std::int32_t boundSq = kNoMatchSq) const;
  // The K-th smallest of min over seen b of |a - b|^2, over the seen points of a (see kRankAll).
  std::int32_t partialDirectedSq(const PointSet16& a, const PointSet16& b, int k,
                                 std::int32_t boundSq = kNoMatchSq) const;
  // H(a, b) = max(h(a, b), h(b, a)).
  std::int32_t symmetricSq(const PointSet16& a, const PointSet16& b,
                           std::int32_t boundSq = kNoMatchSq) const;
  // max(h_kA(a, b), h_kB(b, a)).
  std::int32_t partialSymmetricSq(const PointSet16& a, const PointSet16& b, int kA, int kB,
                                  std::int32_t boundSq = kNoMatchSq) const;

  // The kScanBest entries with the lowest scores (see ScanParams); no heap.
  ScanResult scan(std::span<const BaseEntry16> base, const PointSet16& image,
                  const ScanParams& params) const;

 private:
  explicit HausdorffKernel(const detail::HausdorffOps* ops) : ops_(ops) {}
  const detail::HausdorffOps* ops_;
};

// Correspondences of the best entry: for model slot i, its nearest seen extracted point.
struct ModelMatch {
  int image = -1;  // index into the image set; -1 when the slot is not seen or no point is
  std::int32_t distSq = kNoMatchSq;
  // Slot i and `image` are each other's nearest neighbours, with no tie at either end (an
  // extracted point as near to two model points, or the reverse, is ambiguous): the pairs to trust.
  bool mutual = false;
};
// Fills out[0, model.n) (out.size() must be >= model.n); returns the number of mutual pairs.
// Scalar: it runs once per frame.
int matchModelPoints(const PointSet16& model, const PointSet16& image, std::span<ModelMatch> out);

}  // namespace syclop
