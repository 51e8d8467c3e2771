// Properties of the integer Hausdorff kernels, for every instruction set this machine runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <ostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "syclop/algo/matching/hausdorff.hpp"

namespace syclop {

// Test names and failures show the instruction set by name.
void PrintTo(HausdorffIsa isa, std::ostream* os) {
  *os << isaName(isa);
}

namespace {

constexpr std::int64_t kNoMatch = kNoMatchSq;

// A point set with its padding, owned by the test.
struct Set {
  std::vector<Point16> p;
  int n = 0;
  PointSet16 view() const { return {p.data(), n}; }
};

Set makeSet(const std::vector<Point16>& points) {
  Set s;
  s.n = int(points.size());
  s.p = points;
  s.p.resize(size_t(paddedSize(s.n)), kNotSeen);
  return s;
}

// Random sets: some coordinates anywhere in range, some on a coarse grid near a centre (ties and
// duplicates), some on the range's edges (largest differences); a share of slots not seen.
Set randomSet(std::mt19937& rng, int n, double seenShare) {
  std::uniform_int_distribution<int> full(0, kCoordMax), style(0, 9), grid(-8, 8), edge(0, 1);
  std::bernoulli_distribution seen(seenShare);
  std::vector<Point16> points(size_t(n), kNotSeen);
  for (Point16& q : points) {
    if (!seen(rng)) continue;
    const int s = style(rng);
    if (s < 6) {
      q = {std::int16_t(full(rng)), std::int16_t(full(rng))};
    } else if (s < 9) {
      q = {std::int16_t(6000 + 32 * grid(rng)), std::int16_t(4000 + 32 * grid(rng))};
    } else {
      q = {std::int16_t(edge(rng) * kCoordMax), std::int16_t(edge(rng) * kCoordMax)};
    }
  }
  Set s = makeSet(points);
  EXPECT_TRUE(isValid(s.view()));
  return s;
}

// Double-precision brute force, in pixels: the K-th smallest over seen a of min over seen b of
// the squared distance, scaled back to (1/16 px)^2. Exact: q / 16 and its squares are dyadic.
std::int64_t refPartialSq(const Set& a, const Set& b, int k) {
  std::vector<double> nearest;
  for (int i = 0; i < a.n; ++i) {
    if (!isSeen(a.p[i])) continue;
    double best = INFINITY;
    for (int j = 0; j < b.n; ++j) {
      if (!isSeen(b.p[j])) continue;
      const double dx = toPixels(a.p[i].x) - toPixels(b.p[j].x);
      const double dy = toPixels(a.p[i].y) - toPixels(b.p[j].y);
      best = std::min(best, dx * dx + dy * dy);
    }
    nearest.push_back(best);
  }
  if (k < 0) return kNoMatch;
  if (k == kRankAll) {
    if (nearest.empty()) return 0;
    k = int(nearest.size());
  }
  if (k > int(nearest.size())) return kNoMatch;
  std::sort(nearest.begin(), nearest.end());
  const double px2 = nearest[size_t(k - 1)];
  if (std::isinf(px2)) return kNoMatch;
  const double fixed = px2 * kFixedOne * kFixedOne;
  EXPECT_EQ(fixed, std::floor(fixed));
  return std::int64_t(fixed);
}

std::int64_t refSymmetricSq(const Set& a, const Set& b, int kA, int kB) {
  const std::int64_t ab = refPartialSq(a, b, kA);
  const std::int64_t ba = refPartialSq(b, a, kB);
  return (ab == kNoMatch || ba == kNoMatch) ? kNoMatch : std::max(ab, ba);
}

// What a bounded call must return for an exact value.
std::int64_t bounded(std::int64_t exact, std::int32_t boundSq) {
  return exact <= boundSq ? exact : kNoMatch;
}

std::vector<std::int32_t> boundsAround(std::mt19937& rng, std::int64_t exact) {
  std::vector<std::int32_t> bounds{kNoMatchSq, -1, 0, kMaxDistSq,
                                   std::uniform_int_distribution<std::int32_t>(0, 1 << 20)(rng)};
  if (exact != kNoMatch) {
    for (std::int64_t d : {-1, 0, 1}) bounds.push_back(std::int32_t(exact + d));
  }
  return bounds;
}

const HausdorffKernel& scalar() {
  static const HausdorffKernel k = *HausdorffKernel::create(HausdorffIsa::kScalar);
  return k;
}

class HausdorffIsaTest : public ::testing::TestWithParam<HausdorffIsa> {
 protected:
  void SetUp() override {
    kernel_ = HausdorffKernel::create(GetParam());
    if (!kernel_) {
      GTEST_SKIP() << isaName(GetParam())
                   << " is not compiled for this architecture or this CPU lacks it";
    }
  }
  std::optional<HausdorffKernel> kernel_;
};

// Sizes 0, 1, odd, block edges and the maximum, with not-seen slots.
const int kSizes[] = {0, 1, 2, 3, 7, 8, 9, 12, 15, 16, 17, 31, 33, 40, 63, 64};

// Property: on random sets every function equals the double brute force, squared distances
// exactly, for every rank (including kRankAll, 0 < k <= n, k > n and k < 0).
TEST_P(HausdorffIsaTest, MatchesDoubleBruteForceOnRandomSets) {
  std::mt19937 rng(1234);
  for (int na : kSizes) {
    for (int nb : kSizes) {
      for (double seenShare : {1.0, 0.7}) {
        const Set a = randomSet(rng, na, seenShare);
        const Set b = randomSet(rng, nb, seenShare);
        for (int k : {kRankAll, -1, 1, 2, na / 2 + 1, na, na + 1}) {
          ASSERT_EQ(kernel_->partialDirectedSq(a.view(), b.view(), k), refPartialSq(a, b, k))
              << "na " << na << " nb " << nb << " k " << k;
        }
        ASSERT_EQ(kernel_->directedSq(a.view(), b.view()), refPartialSq(a, b, kRankAll));
        ASSERT_EQ(kernel_->symmetricSq(a.view(), b.view()),
                  refSymmetricSq(a, b, kRankAll, kRankAll));
        const int kA = std::max(1, na * 3 / 4);
        const int kB = std::max(1, nb / 2);
        ASSERT_EQ(kernel_->partialSymmetricSq(a.view(), b.view(), kA, kB),
                  refSymmetricSq(a, b, kA, kB));
      }
    }
  }
}

// Property: with a bound, every function returns the exact value when it is <= the bound and
// kNoMatchSq otherwise — the early exit changes nothing else — and equals the scalar kernel.
TEST_P(HausdorffIsaTest, BoundGivesExactValueOrNoMatchAndEqualsScalar) {
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> size(0, kMaxSetPoints);
  for (int trial = 0; trial < 600; ++trial) {
    const int na = size(rng);
    const int nb = size(rng);
    const Set a = randomSet(rng, na, 0.85);
    const Set b = randomSet(rng, nb, 0.85);
    const int k = std::uniform_int_distribution<int>(0, na)(rng);
    const std::int64_t exactDirected = refPartialSq(a, b, kRankAll);
    const std::int64_t exactPartial = refPartialSq(a, b, k);
    const std::int64_t exactSymmetric = refSymmetricSq(a, b, k, kRankAll);
    for (std::int64_t exact : {exactDirected, exactPartial, exactSymmetric}) {
      for (std::int32_t bound : boundsAround(rng, exact)) {
        const std::int32_t directed = kernel_->directedSq(a.view(), b.view(), bound);
        const std::int32_t partial = kernel_->partialDirectedSq(a.view(), b.view(), k, bound);
        const std::int32_t symmetric =
            kernel_->partialSymmetricSq(a.view(), b.view(), k, kRankAll, bound);
        ASSERT_EQ(directed, bounded(exactDirected, bound));
        ASSERT_EQ(partial, bounded(exactPartial, bound));
        ASSERT_EQ(symmetric, bounded(exactSymmetric, bound));
        ASSERT_EQ(directed, scalar().directedSq(a.view(), b.view(), bound));
        ASSERT_EQ(partial, scalar().partialDirectedSq(a.view(), b.view(), k, bound));
        ASSERT_EQ(symmetric, scalar().partialSymmetricSq(a.view(), b.view(), k, kRankAll, bound));
      }
    }
  }
}

// Property: the largest differences the range allows (opposite corners, next to not-seen slots)
// neither wrap in int16 nor overflow int32, and a not-seen slot is never anyone's nearest.
TEST_P(HausdorffIsaTest, ExtremeCoordinatesStayExact) {
  const Point16 lo{0, 0};
  const Point16 hi{kCoordMax, kCoordMax};
  const Set a = makeSet({lo, kNotSeen, lo, kNotSeen, kNotSeen});
  const Set b = makeSet({kNotSeen, hi, kNotSeen});
  EXPECT_EQ(kernel_->directedSq(a.view(), b.view()), kMaxDistSq);
  EXPECT_EQ(kernel_->symmetricSq(a.view(), b.view()), kMaxDistSq);
  const Set c = makeSet({{0, kCoordMax}, {kCoordMax, 0}});
  EXPECT_EQ(kernel_->symmetricSq(c.view(), b.view()), std::int32_t(kCoordMax) * kCoordMax);
  // A set whose only slots are not seen is empty, whatever the sentinels' mutual distance.
  const Set none = makeSet({kNotSeen, kNotSeen});
  EXPECT_EQ(kernel_->directedSq(a.view(), none.view()), kNoMatchSq);
  EXPECT_EQ(kernel_->directedSq(none.view(), a.view()), 0);
  EXPECT_EQ(kernel_->partialDirectedSq(none.view(), a.view(), 1), kNoMatchSq);
}

// Property: the partial distance is the K-th smallest nearest distance: model point i has its
// only neighbour i + 1 pixels away, so rank k gives (16 k)^2, however the points are ordered.
TEST_P(HausdorffIsaTest, PartialDistanceIsKthSmallest) {
  std::vector<Point16> model, image;
  for (int i = 0; i < 12; ++i) {
    const std::int16_t x = std::int16_t(1000 * (i + 1));
    const std::int16_t y = std::int16_t(500 + 700 * i);
    model.push_back({x, y});
    image.push_back({std::int16_t(x + kFixedOne * (i + 1)), y});
  }
  std::mt19937 rng(5);
  std::shuffle(image.begin(), image.end(), rng);
  std::shuffle(model.begin(), model.end(), rng);
  model.insert(model.begin() + 3, kNotSeen);  // a landmark not seen in the middle
  const Set m = makeSet(model);
  const Set im = makeSet(image);
  for (int k = 1; k <= 12; ++k) {
    const std::int32_t want = (kFixedOne * k) * (kFixedOne * k);
    EXPECT_EQ(kernel_->partialDirectedSq(m.view(), im.view(), k), want) << "k " << k;
    EXPECT_EQ(kernel_->partialDirectedSq(m.view(), im.view(), k, want), want);
    EXPECT_EQ(kernel_->partialDirectedSq(m.view(), im.view(), k, want - 1), kNoMatchSq);
  }
  EXPECT_EQ(kernel_->partialDirectedSq(m.view(), im.view(), 13), kNoMatchSq);
  EXPECT_EQ(kernel_->directedSq(m.view(), im.view()), 12 * 12 * kFixedOne * kFixedOne);
}

// Property: equal distances rank as many times as they occur (the K-th smallest of
// d, d, d, 2d, 2d, 2d, ... is d for K = 1..3, 2d for K = 4..6, ...), in both directions.
TEST_P(HausdorffIsaTest, EqualDistancesKeepTheirRanks) {
  std::vector<Point16> model, image;
  for (int i = 0; i < 12; ++i) {
    const std::int16_t x = std::int16_t(1000 * (i + 1));
    const std::int16_t y = std::int16_t(500 + 700 * i);
    model.push_back({x, y});
    image.push_back({std::int16_t(x + kFixedOne * (i / 3 + 1)), y});
  }
  std::mt19937 rng(9);
  std::shuffle(image.begin(), image.end(), rng);
  const Set m = makeSet(model);
  const Set im = makeSet(image);
  for (int k = 1; k <= 12; ++k) {
    const std::int32_t d = kFixedOne * ((k - 1) / 3 + 1);
    EXPECT_EQ(kernel_->partialDirectedSq(m.view(), im.view(), k), d * d) << "k " << k;
    EXPECT_EQ(kernel_->partialDirectedSq(im.view(), m.view(), k), d * d) << "k " << k;
  }
}

// A base like the real one, small: entries are perturbed copies of a few views (so scores
// spread out), with exact duplicates (so equal scores must be ordered by entry) and not-seen
// landmarks. The image has imageSize slots: one entry's points with noise and one missed, then
// clutter, shuffled, with a not-seen slot.
struct ScanCase {
  std::vector<BaseEntry16> base;
  Set image;
};

ScanCase makeScanCase(std::mt19937& rng, int entries, int imageSize) {
  ScanCase c;
  std::uniform_int_distribution<int> coord(500, 12000), shift(-400, 400), noise(-6, 6), slot(0, 11);
  std::bernoulli_distribution hidden(0.12), duplicate(0.1);
  std::vector<Point16> views[4];
  for (auto& v : views) {
    for (int i = 0; i < 12; ++i) v.push_back({std::int16_t(coord(rng)), std::int16_t(coord(rng))});
  }
  for (int e = 0; e < entries; ++e) {
    if (e > 0 && duplicate(rng)) {
      c.base.push_back(c.base[size_t(std::uniform_int_distribution<int>(0, e - 1)(rng))]);
      continue;
    }
    const auto& v = views[size_t(e % 4)];
    const int sx = shift(rng);
    const int sy = shift(rng);
    BaseEntry16 entry;
    for (int i = 0; i < 12; ++i) {
      if (hidden(rng)) continue;
      entry.p[size_t(i)] = {std::int16_t(v[size_t(i)].x + sx), std::int16_t(v[size_t(i)].y + sy)};
    }
    c.base.push_back(entry);
  }
  std::vector<Point16> image;
  const BaseEntry16& truth = c.base[size_t(entries / 3)];
  const int missing = slot(rng);
  for (int i = 0; i < 12; ++i) {
    const Point16 q = truth.p[size_t(i)];
    if (!isSeen(q) || i == missing) continue;
    image.push_back({std::int16_t(q.x + noise(rng)), std::int16_t(q.y + noise(rng))});
  }
  std::shuffle(image.begin(), image.end(), rng);
  while (int(image.size()) < kMaxSetPoints) {
    image.push_back({std::int16_t(coord(rng)), std::int16_t(coord(rng))});
  }
  image.resize(size_t(imageSize - 1));
  std::shuffle(image.begin(), image.end(), rng);
  image.insert(image.begin() + (imageSize > 1 ? 1 : 0), kNotSeen);
  c.image = makeSet(image);
  EXPECT_TRUE(isValid(c.image.view()));
  for (const BaseEntry16& e : c.base) EXPECT_TRUE(isValid(e));
  return c;
}

int seenCount(const Set& s) {
  return int(std::count_if(s.p.begin(), s.p.end(), [](Point16 q) { return isSeen(q); }));
}

Set entrySet(const BaseEntry16& e) {
  return makeSet({e.p.begin(), e.p.end()});
}

// The reference scan: score every entry exactly, sort stably, keep what passes the limit.
std::vector<EntryScore> bruteForceScan(const ScanCase& c, const ScanParams& params) {
  std::vector<EntryScore> all;
  for (int e = 0; e < int(c.base.size()); ++e) {
    const Set m = entrySet(c.base[size_t(e)]);
    const std::int64_t s = refSymmetricSq(m, c.image, params.modelRank, params.imageRank);
    if (s != kNoMatch && s <= params.maxScoreSq && s <= kMaxDistSq) {
      all.push_back({e, std::int32_t(s)});
    }
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const EntryScore& x, const EntryScore& y) { return x.scoreSq < y.scoreSq; });
  if (all.size() > size_t(kScanBest)) all.resize(size_t(kScanBest));
  return all;
}

// Property: the scan returns exactly the top kScanBest of a brute-force stable sort of exact
// scores, whatever early exits it took; so the winner never depends on them.
TEST_P(HausdorffIsaTest, ScanReturnsBruteForceTopN) {
  std::mt19937 rng(2024);
  // Every image size in blocks of kPointPad, 1 to 8.
  for (int imageSize : {6, 13, 20, 30, 37, 44, 55, 64}) {
    const ScanCase c = makeScanCase(rng, 700, imageSize);
    const int seenImage = seenCount(c.image);
    const ScanParams cases[] = {
        {},
        {9, 8, kMaxDistSq},
        {9, 6, pixelsToDistSq(30.0)},
        {11, 6, pixelsToDistSq(60.0)},
        {9, 8, pixelsToDistSq(1.0)},  // fewer than kScanBest get in
        {1, 1, kMaxDistSq},
        {13, 4, kMaxDistSq},  // more landmarks than an entry has: nothing
        {9, seenImage, kMaxDistSq},
        {9, seenImage + 1, kMaxDistSq},  // more than the image has: nothing
        {9, 8, 0},
    };
    for (const ScanParams& params : cases) {
      const std::vector<EntryScore> want = bruteForceScan(c, params);
      const ScanResult got = kernel_->scan(c.base, c.image.view(), params);
      ASSERT_EQ(got.count, int(want.size()))
          << "image size " << imageSize << " ranks " << params.modelRank << "/" << params.imageRank;
      for (int i = 0; i < got.count; ++i) {
        EXPECT_EQ(got.best[size_t(i)].entry, want[size_t(i)].entry) << "place " << i;
        EXPECT_EQ(got.best[size_t(i)].scoreSq, want[size_t(i)].scoreSq) << "place " << i;
      }
    }
  }
}

// Property: entries with equal scores are reported in base order, and a score equal to
// maxScoreSq is reported: copies of one entry, the image that entry moved by (3, 4) units, so
// both directions score exactly 25 for every copy.
TEST_P(HausdorffIsaTest, ScanKeepsTiesInBaseOrderAndTheLimitInclusive) {
  std::mt19937 rng(11);
  const ScanCase other = makeScanCase(rng, 40, 12);
  BaseEntry16 copy = other.base[7];  // moved, so that no entry of `other` equals it
  for (Point16& q : copy.p) {
    if (isSeen(q)) q = {std::int16_t(q.x + 40), std::int16_t(q.y + 40)};
  }
  std::vector<BaseEntry16> base;
  std::vector<std::int32_t> copies;
  for (int i = 0; i < 40; ++i) {
    if (i % 3 == 1) {
      copies.push_back(std::int32_t(base.size()));
      base.push_back(copy);
    }
    base.push_back(other.base[size_t(i)]);
  }
  std::vector<Point16> image;
  for (const Point16& q : copy.p) {
    if (isSeen(q)) image.push_back({std::int16_t(q.x + 3), std::int16_t(q.y + 4)});
  }
  const Set im = makeSet(image);
  for (std::int32_t limit : {kMaxDistSq, 25}) {
    const ScanResult got = kernel_->scan(base, im.view(), {kRankAll, kRankAll, limit});
    ASSERT_EQ(got.count, kScanBest);
    for (int i = 0; i < kScanBest; ++i) {
      EXPECT_EQ(got.best[size_t(i)].entry, copies[size_t(i)]);
      EXPECT_EQ(got.best[size_t(i)].scoreSq, 25);
    }
  }
  EXPECT_EQ(kernel_->scan(base, im.view(), {kRankAll, kRankAll, 24}).count, 0);
}

// Property: the scan of an image with no seen point, or an empty base, reports nothing.
TEST_P(HausdorffIsaTest, ScanOfNothingReportsNothing) {
  std::mt19937 rng(3);
  const ScanCase c = makeScanCase(rng, 50, 14);
  const Set none = makeSet({kNotSeen});
  EXPECT_EQ(kernel_->scan(c.base, none.view(), {}).count, 0);
  EXPECT_EQ(kernel_->scan({}, c.image.view(), {}).count, 0);
}

INSTANTIATE_TEST_SUITE_P(Isa, HausdorffIsaTest,
                         ::testing::Values(HausdorffIsa::kScalar, HausdorffIsa::kSse41,
                                           HausdorffIsa::kAvx2, HausdorffIsa::kNeon),
                         [](const ::testing::TestParamInfo<HausdorffIsa>& info) {
                           switch (info.param) {
                             case HausdorffIsa::kScalar:
                               return std::string("Scalar");
                             case HausdorffIsa::kSse41:
                               return std::string("Sse41");
                             case HausdorffIsa::kAvx2:
                               return std::string("Avx2");
                             case HausdorffIsa::kNeon:
                               return std::string("Neon");
                           }
                           return std::string("Unknown");
                         });

// Property: the start-up choice is the widest instruction set that create() grants here.
TEST(Hausdorff, BestIsWidestAvailable) {
  const HausdorffIsa best = HausdorffKernel::best().isa();
  if (HausdorffKernel::create(HausdorffIsa::kAvx2)) {
    EXPECT_EQ(best, HausdorffIsa::kAvx2);
  } else if (HausdorffKernel::create(HausdorffIsa::kNeon)) {
    EXPECT_EQ(best, HausdorffIsa::kNeon);
  } else if (HausdorffKernel::create(HausdorffIsa::kSse41)) {
    EXPECT_EQ(best, HausdorffIsa::kSse41);
  } else {
    EXPECT_EQ(best, HausdorffIsa::kScalar);
  }
  EXPECT_TRUE(HausdorffKernel::create(HausdorffIsa::kScalar).has_value());
}

// Property: quantization rounds to the nearest 1/16 px and turns anything outside
// [0, kCoordMax] (or not finite) into kNotSeen, which is what keeps the kernels exact.
TEST(Hausdorff, QuantizationRoundsAndEnforcesTheRange) {
  Point16 q;
  ASSERT_TRUE(quantizePoint(350.8507, 138.2046, &q));
  EXPECT_EQ(q.x, 5614);  // 350.8507 * 16 = 5613.61
  EXPECT_EQ(q.y, 2211);  // 138.2046 * 16 = 2211.27
  ASSERT_TRUE(quantizePoint(0.0, 1023.96, &q));
  EXPECT_EQ(q.x, 0);
  EXPECT_EQ(q.y, kCoordMax);
  ASSERT_TRUE(quantizePoint(-0.03, 767.5, &q));  // -0.48 units rounds to 0
  EXPECT_EQ(q.x, 0);
  EXPECT_EQ(q.y, 12280);
  for (auto [u, v] : {std::pair{-0.04, 10.0}, {10.0, 1023.97}, {NAN, 1.0}, {1.0, INFINITY}}) {
    EXPECT_FALSE(quantizePoint(u, v, &q)) << u << ", " << v;
    EXPECT_EQ(q.x, kNotSeenCoord);
    EXPECT_EQ(q.y, kNotSeenCoord);
  }
  EXPECT_EQ(toPixels(5614), 350.875);
  EXPECT_EQ(pixelsToDistSq(2.0), 1024);
  EXPECT_EQ(distSqToPixels(1024), 2.0);
  EXPECT_EQ(pixelsToDistSq(1e9), kNoMatchSq);
}

// Property: isValid accepts exactly the sets the kernels are exact on.
TEST(Hausdorff, IsValidChecksRangeSentinelsAndPadding) {
  EXPECT_TRUE(isValid(makeSet({{0, 0}, kNotSeen, {kCoordMax, 5}}).view()));
  EXPECT_TRUE(isValid(PointSet16{nullptr, 0}));
  EXPECT_FALSE(isValid(makeSet({{-1, 0}}).view()));
  EXPECT_FALSE(isValid(makeSet({{kNotSeenCoord, 0}}).view()));  // half a sentinel
  EXPECT_FALSE(isValid(makeSet({{0, std::int16_t(kCoordMax + 1)}}).view()));
  Set badPadding = makeSet({{1, 1}});
  badPadding.p[5] = {1, 1};
  EXPECT_FALSE(isValid(badPadding.view()));
  EXPECT_FALSE(isValid(PointSet16{nullptr, 3}));
  EXPECT_FALSE(isValid(PointSet16{badPadding.p.data(), kMaxSetPoints + 1}));
  EXPECT_TRUE(isValid(BaseEntry16{}));
}

// Property: ImagePoints keeps one slot per pushed point (out-of-range ones as kNotSeen), keeps
// its padding not seen across clear(), and refuses points beyond its capacity.
TEST(Hausdorff, ImagePointsKeepIndicesAndPadding) {
  ImagePoints points;
  EXPECT_TRUE(points.push(10.0, 20.0));
  EXPECT_FALSE(points.push(-5.0, 20.0));
  EXPECT_TRUE(points.push(Point16{7, 8}));
  EXPECT_FALSE(points.push(Point16{7, -8}));
  ASSERT_EQ(points.size(), 4);
  EXPECT_EQ(points[0].x, 160);
  EXPECT_FALSE(isSeen(points[1]));
  EXPECT_FALSE(isSeen(points[3]));
  EXPECT_TRUE(isValid(points.view()));
  points.clear();
  EXPECT_EQ(points.size(), 0);
  for (int i = 0; i < kMaxSetPoints; ++i) EXPECT_TRUE(points.push(1.0 * i, 2.0));
  EXPECT_FALSE(points.push(1.0, 1.0));
  EXPECT_EQ(points.size(), kMaxSetPoints);
  points.clear();
  points.push(1.0, 1.0);
  EXPECT_TRUE(isValid(points.view()));
}

// Brute-force correspondences: nearest with ties resolved to the lower index, mutual when both
// ends agree and neither has a tie.
std::vector<ModelMatch> refMatches(const Set& model, const Set& image) {
  auto nearest = [](const Set& from, int i, const Set& to, bool* tie) {
    int best = -1;
    std::int64_t bestSq = kNoMatch;
    *tie = false;
    for (int j = 0; j < to.n; ++j) {
      if (!isSeen(to.p[size_t(j)])) continue;
      const double dx = toPixels(from.p[size_t(i)].x) - toPixels(to.p[size_t(j)].x);
      const double dy = toPixels(from.p[size_t(i)].y) - toPixels(to.p[size_t(j)].y);
      const auto d = std::int64_t((dx * dx + dy * dy) * 256.0);
      if (d < bestSq) {
        bestSq = d;
        best = j;
        *tie = false;
      } else if (d == bestSq) {
        *tie = true;
      }
    }
    return std::pair{best, bestSq};
  };
  std::vector<ModelMatch> out(size_t(model.n));
  for (int i = 0; i < model.n; ++i) {
    if (!isSeen(model.p[size_t(i)])) continue;
    bool tie = false;
    bool backTie = false;
    const auto [j, d] = nearest(model, i, image, &tie);
    if (j < 0) continue;
    out[size_t(i)].image = j;
    out[size_t(i)].distSq = std::int32_t(d);
    out[size_t(i)].mutual = !tie && nearest(image, j, model, &backTie).first == i && !backTie;
  }
  return out;
}

// Property: matchModelPoints gives each model point its nearest extracted point and flags the
// mutual, unambiguous pairs — checked by hand on a small case and by brute force on random ones.
TEST(Hausdorff, MatchModelPointsFindsMutualNearestPairs) {
  // Model 0 and 1 both have image 0 nearest (image 0 is nearer model 0); model 2 is at equal
  // distance from images 1 and 2; model 4 has image 3 to itself.
  const Set model = makeSet({{100, 100}, {130, 100}, {1000, 1000}, kNotSeen, {5000, 5000}});
  const Set image = makeSet({{105, 100}, {990, 1000}, {1010, 1000}, {5003, 5004}, {9000, 9000}});
  std::vector<ModelMatch> got(size_t(model.n));
  EXPECT_EQ(matchModelPoints(model.view(), image.view(), got), 2);
  EXPECT_EQ(got[0].image, 0);
  EXPECT_EQ(got[0].distSq, 25);
  EXPECT_TRUE(got[0].mutual);
  EXPECT_EQ(got[1].image, 0);
  EXPECT_FALSE(got[1].mutual);
  EXPECT_EQ(got[2].image, 1);
  EXPECT_FALSE(got[2].mutual);
  EXPECT_EQ(got[3].image, -1);
  EXPECT_FALSE(got[3].mutual);
  EXPECT_EQ(got[4].image, 3);
  EXPECT_EQ(got[4].distSq, 25);
  EXPECT_TRUE(got[4].mutual);

  std::mt19937 rng(77);
  for (int trial = 0; trial < 300; ++trial) {
    const Set m = randomSet(rng, std::uniform_int_distribution<int>(0, 16)(rng), 0.8);
    const Set im = randomSet(rng, std::uniform_int_distribution<int>(0, 64)(rng), 0.9);
    std::vector<ModelMatch> out(size_t(m.n));
    const int mutual = matchModelPoints(m.view(), im.view(), out);
    const std::vector<ModelMatch> want = refMatches(m, im);
    int wantMutual = 0;
    for (int i = 0; i < m.n; ++i) {
      ASSERT_EQ(out[size_t(i)].image, want[size_t(i)].image);
      ASSERT_EQ(out[size_t(i)].distSq, want[size_t(i)].distSq);
      ASSERT_EQ(out[size_t(i)].mutual, want[size_t(i)].mutual);
      wantMutual += want[size_t(i)].mutual;
    }
    ASSERT_EQ(mutual, wantMutual);
  }
}

}  // namespace
}  // namespace syclop
