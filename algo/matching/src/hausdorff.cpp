// Hausdorff matching: fixed-point entry of points, choice of instruction set, the symmetric
// forms on top of the per-ISA kernels, and the correspondences of the best entry.
#include "syclop/algo/matching/hausdorff.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "hausdorff_ops.hpp"

namespace syclop {
namespace {

bool quantizeAxis(double u, std::int16_t* q) {
  const double s = u * kFixedOne;
  // Written so that NaN fails too.
  if (!(s >= -0.5 && s < kCoordMax + 0.5)) return false;
  *q = std::int16_t(std::floor(s + 0.5));
  return true;
}

bool inRange(std::int16_t c) {
  return c >= 0 && c <= kCoordMax;
}

bool sizeOk(const PointSet16& s) {
  return s.n >= 0 && s.n <= kMaxSetPoints && (s.n == 0 || s.p != nullptr);
}

std::int32_t distSq(Point16 a, Point16 b) {
  const std::int32_t dx = std::int32_t(a.x) - b.x;
  const std::int32_t dy = std::int32_t(a.y) - b.y;
  return dx * dx + dy * dy;
}

}  // namespace

bool quantizePoint(double u, double v, Point16* out) {
  Point16 q;
  if (!quantizeAxis(u, &q.x) || !quantizeAxis(v, &q.y)) {
    *out = kNotSeen;
    return false;
  }
  *out = q;
  return true;
}

std::int32_t pixelsToDistSq(double px) {
  const double d = px * kFixedOne;
  if (!(d * d < double(kNoMatchSq))) return kNoMatchSq;
  return std::int32_t(std::lround(d * d));
}

double distSqToPixels(std::int32_t distSq) {
  return std::sqrt(double(distSq)) / kFixedOne;
}

bool isValid(const PointSet16& set) {
  if (!sizeOk(set)) return false;
  for (int i = 0; i < paddedSize(set.n); ++i) {
    const Point16 q = set.p[i];
    const bool notSeen = q.x == kNotSeenCoord && q.y == kNotSeenCoord;
    if (i >= set.n ? !notSeen : !(notSeen || (inRange(q.x) && inRange(q.y)))) return false;
  }
  return true;
}

bool isValid(const BaseEntry16& entry) {
  return isValid(entry.view());
}

bool ImagePoints::push(double u, double v) {
  if (n_ == kMaxSetPoints) return false;
  return quantizePoint(u, v, &p_[n_++]);
}

bool ImagePoints::push(Point16 q) {
  if (n_ == kMaxSetPoints) return false;
  const bool ok = inRange(q.x) && inRange(q.y);
  p_[n_++] = ok ? q : kNotSeen;
  return ok;
}

void ImagePoints::clear() {
  std::fill(p_.begin(), p_.begin() + n_, kNotSeen);
  n_ = 0;
}

const char* isaName(HausdorffIsa isa) {
  switch (isa) {
    case HausdorffIsa::kScalar:
      return "scalar";
    case HausdorffIsa::kSse41:
      return "sse4.1";
    case HausdorffIsa::kAvx2:
      return "avx2";
    case HausdorffIsa::kNeon:
      return "neon";
  }
  return "?";
}

std::optional<HausdorffKernel> HausdorffKernel::create(HausdorffIsa isa) {
  const detail::HausdorffOps* ops = nullptr;
  switch (isa) {
    case HausdorffIsa::kScalar:
      ops = detail::hausdorffOpsScalar();
      break;
    case HausdorffIsa::kSse41:
      ops = detail::hausdorffOpsSse41();
      break;
    case HausdorffIsa::kAvx2:
      ops = detail::hausdorffOpsAvx2();
      break;
    case HausdorffIsa::kNeon:
      ops = detail::hausdorffOpsNeon();
      break;
  }
  if (ops == nullptr) return std::nullopt;
  return HausdorffKernel(ops);
}

const HausdorffKernel& HausdorffKernel::best() {
  static const HausdorffKernel chosen = [] {
    for (HausdorffIsa isa : {HausdorffIsa::kAvx2, HausdorffIsa::kNeon, HausdorffIsa::kSse41}) {
      if (std::optional<HausdorffKernel> k = create(isa)) return *k;
    }
    return HausdorffKernel(detail::hausdorffOpsScalar());
  }();
  return chosen;
}

HausdorffIsa HausdorffKernel::isa() const {
  return ops_->isa;
}

std::int32_t HausdorffKernel::directedSq(const PointSet16& a, const PointSet16& b,
                                         std::int32_t boundSq) const {
  return partialDirectedSq(a, b, kRankAll, boundSq);
}

std::int32_t HausdorffKernel::partialDirectedSq(const PointSet16& a, const PointSet16& b, int k,
                                                std::int32_t boundSq) const {
  assert(isValid(a) && isValid(b));
  if (!sizeOk(a) || !sizeOk(b) || k < 0) return kNoMatchSq;
  return ops_->partialDirectedSq(a, b, k, boundSq);
}

std::int32_t HausdorffKernel::symmetricSq(const PointSet16& a, const PointSet16& b,
                                          std::int32_t boundSq) const {
  return partialSymmetricSq(a, b, kRankAll, kRankAll, boundSq);
}

std::int32_t HausdorffKernel::partialSymmetricSq(const PointSet16& a, const PointSet16& b, int kA,
                                                 int kB, std::int32_t boundSq) const {
  // Both directions must be within the bound for their maximum to be.
  const std::int32_t ab = partialDirectedSq(a, b, kA, boundSq);
  if (ab == kNoMatchSq) return kNoMatchSq;
  const std::int32_t ba = partialDirectedSq(b, a, kB, boundSq);
  if (ba == kNoMatchSq) return kNoMatchSq;
  return std::max(ab, ba);
}

ScanResult HausdorffKernel::scan(std::span<const BaseEntry16> base, const PointSet16& image,
                                 const ScanParams& params) const {
  assert(isValid(image));
  if (!sizeOk(image)) return {};
  return ops_->scan(base, image, params);
}

int matchModelPoints(const PointSet16& model, const PointSet16& image, std::span<ModelMatch> out) {
  assert(isValid(model) && isValid(image) && out.size() >= size_t(model.n));
  if (!sizeOk(model) || !sizeOk(image) || out.size() < size_t(model.n)) return 0;
  // Nearest seen model slot of each image point, and whether another slot is as near.
  int nearestModel[kMaxSetPoints];
  bool modelTie[kMaxSetPoints];
  for (int j = 0; j < image.n; ++j) {
    nearestModel[j] = -1;
    modelTie[j] = false;
    if (!isSeen(image.p[j])) continue;
    std::int32_t best = kNoMatchSq;
    for (int i = 0; i < model.n; ++i) {
      if (!isSeen(model.p[i])) continue;
      const std::int32_t d = distSq(model.p[i], image.p[j]);
      if (d < best) {
        best = d;
        nearestModel[j] = i;
        modelTie[j] = false;
      } else if (d == best) {
        modelTie[j] = true;
      }
    }
  }
  int mutual = 0;
  for (int i = 0; i < model.n; ++i) {
    ModelMatch m;
    bool tie = false;
    if (isSeen(model.p[i])) {
      for (int j = 0; j < image.n; ++j) {
        if (!isSeen(image.p[j])) continue;
        const std::int32_t d = distSq(model.p[i], image.p[j]);
        if (d < m.distSq) {
          m.distSq = d;
          m.image = j;
          tie = false;
        } else if (d == m.distSq) {
          tie = true;
        }
      }
    }
    m.mutual = m.image >= 0 && !tie && nearestModel[m.image] == i && !modelTie[m.image];
    mutual += m.mutual;
    out[i] = m;
  }
  return mutual;
}

}  // namespace syclop
