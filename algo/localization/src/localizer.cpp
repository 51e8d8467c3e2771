// The localization pipeline: extraction, base scan, fine search, refinement, LM (SPEC §7).
#include "syclop/algo/localization/localizer.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>

#include <Eigen/QR>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {

namespace {

using Clock = std::chrono::steady_clock;
double microsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

LocalizeStatus statusOf(PoseRejection r) {
  switch (r) {
    case PoseRejection::kNone:
      return LocalizeStatus::kOk;
    case PoseRejection::kNotConverged:
    case PoseRejection::kDiverged:
      return LocalizeStatus::kDiverged;
    case PoseRejection::kTooFewInliers:
      return LocalizeStatus::kTooFewPoints;
    case PoseRejection::kPointNotSeen:
      return LocalizeStatus::kNoMatch;
    case PoseRejection::kIllConditioned:
      return LocalizeStatus::kIllPosed;
    case PoseRejection::kRmsTooHigh:
      return LocalizeStatus::kHighRms;
  }
  return LocalizeStatus::kDiverged;
}

// The paper's refinement (SPEC §7): a 100 mm window sampled every 25 mm, then a 50 mm window
// every 12.5 mm about the best sample; at each sample only the orientation is optimised.
constexpr SearchGrid kRefineStages[2] = {{50, 25, 1.0, 0.25}, {25, 12.5, 0.25, 0.0625}};

// Samples each side of the centre, in x and y and in orientation (at most 63 orientations: the
// search keeps sets of them in 64 bits).
struct GridShape {
  int n, nYaw;
  explicit GridShape(const SearchGrid& g)
      : n(int(std::lround(g.halfMm / g.stepMm))),
        nYaw(std::min(int(std::lround(g.yawHalfDeg / g.yawStepDeg)), 31)) {}
  int side() const { return 2 * n + 1; }
  int yaws() const { return 2 * nYaw + 1; }
};

// A squared fixed-point distance plus px pixels: the slack between two approximations of one
// score, e.g. the base's exact model and the search's virtual model with turned images.
constexpr double kModelSlackPx = 1.0;
std::int32_t widenedSq(std::int32_t distSq, double px) {
  if (distSq >= kMaxDistSq) return kMaxDistSq;
  const double d = std::sqrt(double(distSq)) + px * kFixedOne;
  return std::int32_t(std::min(d * d, double(kMaxDistSq)));
}

// A squared distance times ratio^2, at most kMaxDistSq.
constexpr double kUnlimited = 1e9;
std::int32_t scaledSq(std::int32_t distSq, double ratio) {
  return std::int32_t(std::min(double(distSq) * ratio * ratio, double(kMaxDistSq)));
}

// Inserts `item` into list[0, n), kept sorted by scoreSq (later equal scores after earlier ones)
// and at most `cap` long; returns the new length.
std::int32_t scoreOf(std::int32_t scoreSq) {
  return scoreSq;
}
template <class T>
std::int32_t scoreOf(const T& item) {
  return item.scoreSq;
}
template <class T>
int insertSorted(std::span<T> list, int n, int cap, const T& item) {
  int at = std::min(n, cap);
  while (at > 0 && scoreOf(list[at - 1]) > scoreOf(item)) {
    if (at < cap) list[at] = list[at - 1];
    --at;
  }
  if (at == cap) return n;
  list[at] = item;
  return std::min(n + 1, cap);
}

// insertSorted, unless an entry of list[0, n) that `same` says is the same as `item` scores as
// well or better: one that scores worse is replaced.
template <class T, class Same>
int insertDistinct(std::span<T> list, int n, int cap, const T& item, const Same& same) {
  int k = 0;
  while (k < n && !same(list[k])) ++k;
  if (k < n) {
    if (list[k].scoreSq <= item.scoreSq) return n;
    std::copy(list.begin() + k + 1, list.begin() + n, list.begin() + k);
    --n;
  }
  return insertSorted(list, n, cap, item);
}

// The tilts (rx, ry, radians) of a hexagonal grid stepDeg apart within maxDeg, level excluded
// (it is searched first), nearest to level first and in the order made where as near. Point
// (i, j) of the grid is step (i + j / 2, j sqrt(3) / 2), at step sqrt(i^2 + i j + j^2) from
// level: that integer orders them exactly.
std::vector<std::array<double, 2>> hexagonalTilts(double maxDeg, double stepDeg) {
  struct Tilt {
    int ring;
    std::array<double, 2> r;
  };
  std::vector<Tilt> grid;
  if (maxDeg > 0 && stepDeg > 0) {
    const int n = int(std::ceil(maxDeg / stepDeg)) + 1;
    for (int j = -n; j <= n; ++j)
      for (int i = -2 * n; i <= 2 * n; ++i) {
        const int ring = i * i + i * j + j * j;
        if (ring > 0 && stepDeg * std::sqrt(double(ring)) <= maxDeg + 1e-9)
          grid.push_back(
              {ring,
               {degToRad((i + 0.5 * j) * stepDeg), degToRad(j * std::sqrt(3.0) / 2 * stepDeg)}});
      }
  }
  std::stable_sort(grid.begin(), grid.end(),
                   [](const Tilt& p, const Tilt& q) { return p.ring < q.ring; });
  std::vector<std::array<double, 2>> tilts;
  for (const Tilt& t : grid) tilts.push_back(t.r);
  return tilts;
}

// Lattice positions along one side of a grid of n positions `step` apart.
int latticeSide(int n, double step, const SearchGrid& fine) {
  return int(std::lround((n - 1) * step / fine.stepMm)) + GridShape(fine).side();
}

}  // namespace

double Localizer::memoryBytes(const BaseGrid& grid, const LocalizerConfig& config) {
  return double(latticeSide(grid.nx, grid.step, config.fine)) *
             double(latticeSide(grid.ny, grid.step, config.fine)) * double(sizeof(ModelView)) +
         double(grid.positionCount()) * double(sizeof(ModelView));
}

const char* localizeStatusName(LocalizeStatus s) {
  switch (s) {
    case LocalizeStatus::kOk:
      return "ok";
    case LocalizeStatus::kBadFrame:
      return "bad frame";
    case LocalizeStatus::kTooFewPoints:
      return "too few points";
    case LocalizeStatus::kNoMatch:
      return "no match";
    case LocalizeStatus::kAmbiguous:
      return "ambiguous";
    case LocalizeStatus::kDiverged:
      return "diverged";
    case LocalizeStatus::kHighRms:
      return "high rms";
    case LocalizeStatus::kIllPosed:
      return "ill-posed";
  }
  return "?";
}

Localizer::Localizer(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                     const ImageBaseView& base, const LocalizerConfig& config)
    : sensor_(sensor),
      base_(base),
      config_(config),
      extractor_(sensor, config.extractor),
      dimExtractor_(sensor, config.dimExtractor),
      solver_(sensor, config.solver),
      bearingSolver_(sensor, bearingSolverOptions(config.solver)),
      kernel_(&HausdorffKernel::best()) {
  landmarks_.assign(
      landmarks.begin(),
      landmarks.begin() + std::ptrdiff_t(std::min(landmarks.size(), kMaxMapLandmarks)));
  projectPinhole(sensor.params(), sensor.params().ct, &apexPx_);
  // Which way a turn of the sensor about its axis turns the image about the apex image: the
  // sign depends on the camera looking up at a mirror (image mirrored), so measure it.
  const Vec3<double> probe(1000, 0, -60);
  Vec2<double> a, b;
  Pose<double> p;
  projectVirtual(sensor_, PoseTransform<double>(p), probe, &a);
  p.r.z() = 0.01;
  projectVirtual(sensor_, PoseTransform<double>(p), probe, &b);
  const double angA = std::atan2(a.y() - apexPx_.y(), a.x() - apexPx_.x());
  const double angB = std::atan2(b.y() - apexPx_.y(), b.x() - apexPx_.x());
  imageTurn_ = wrapAngle(angB - angA) > 0 ? 1 : -1;
  const double au = sensor.params().au;
  const double av = sensor.params().av;
  const double scale = std::sqrt(au * av);
  normal_ = Vec2<double>(scale / au, scale / av);
  normalMax_ = normal_.maxCoeff();
  measureTiltGain();
  tilts_ = hexagonalTilts(config_.maxTiltDeg, config_.tiltStepDeg);
  // The lattice covers the base's positions and the fine search's reach about them.
  const GridShape fine(config_.fine);
  const double step = config_.fine.stepMm;
  latticeX0_ = base_.grid.x0 - fine.n * step;
  latticeY0_ = base_.grid.y0 - fine.n * step;
  latticeNx_ = latticeSide(base_.grid.nx, base_.grid.step, config_.fine);
  latticeNy_ = latticeSide(base_.grid.ny, base_.grid.step, config_.fine);
  lattice_.resize(std::size_t(latticeNx_) * latticeNy_);
  for (int i = 0; i < latticeNx_; ++i)
    for (int j = 0; j < latticeNy_; ++j) {
      const double x = latticeX0_ + i * step;
      const double y = latticeY0_ + j * step;
      ModelView& v = lattice_[std::size_t(i) * latticeNy_ + j];
      v = viewFrom(x, y, 0);
      v.turnSlack = measureTurnSlack(v, x, y);
      maxTurnSlack_ = std::max(maxTurnSlack_, v.turnSlack);
    }
  // The base's positions, from the images it stores.
  baseViews_.resize(base_.entries.size());
  for (std::size_t pos = 0; pos < baseViews_.size(); ++pos) {
    ModelView& v = baseViews_[pos];
    v = ModelView{};
    v.slots = base_.slots[pos];
    for (int k = 0; k < kEntryPoints; ++k) {
      const Point16 q = base_.entries[pos].p[std::size_t(k)];
      if (!isSeen(q) || v.slots.id[std::size_t(k)] >= landmarks_.size()) continue;
      const Vec2<double> n =
          (Vec2<double>(toPixels(q.x), toPixels(q.y)) - apexPx_).cwiseProduct(normal_);
      v.radius[std::size_t(k)] = float(n.norm());
      v.angle[std::size_t(k)] = float(std::atan2(n.y(), n.x()));
      v.seen |= 1u << k;
    }
    const Pose<double> p = base_.grid.pose(pos);
    v.turnSlack = measureTurnSlack(v, p.t.x(), p.t.y());
  }
  positionOrder_.resize(baseViews_.size());
  baseTurns_.resize(std::size_t(std::max(base_.grid.orientations, 0)));
  for (std::size_t k = 0; k < baseTurns_.size(); ++k) {
    const double a = imageTurn_ * double(k) * base_.grid.orientationStep();
    baseTurns_[k] = {float(std::cos(a)), float(std::sin(a))};
  }
  const int candidates = fine.side() * fine.side();
  int yaws = fine.yaws();
  int views = 0;
  for (const SearchGrid& stage : kRefineStages) {
    const GridShape shape(stage);
    views = std::max(views, shape.side() * shape.side());
    yaws = std::max(yaws, shape.yaws());
  }
  candidates_.resize(std::size_t(std::max(candidates, views)));
  views_.resize(std::size_t(views));
  entries_.resize(std::size_t(std::max(yaws, 64)));
  useRunner(nullptr);
}

void Localizer::useRunner(ShareRunner* runner) {
  runner_ = runner;
  const int shares = runner == nullptr ? 1 : std::max(runner->shares(), 1);
  scanShares_.resize(std::size_t(shares));
  for (ScanShare& share : scanShares_) {
    share.entries.resize(entries_.size());
    share.candidates.resize(candidates_.size());
  }
  merged_.resize(std::size_t(shares) * kMaxWindows);
}

void Localizer::measureTiltGain() {
  // Points 2 m away at elevations every quarter degree and 16 bearings, projected from a level
  // sensor and from one tilted by a milliradian about x, then about y. Per elevation, each
  // derivative is fitted over the bearings with c0 + c1 cos(angle) + c2 sin(angle); the
  // elevation's mean image radius places it in the table, filled between by interpolation.
  constexpr int kBearings = 16;
  constexpr double kDelta = 1e-3;
  struct Sample {
    double radius;
    TiltGain gain;
  };
  std::vector<Sample> samples;
  const auto polarOf = [&](const Vec2<double>& px) {
    const Vec2<double> n = (px - apexPx_).cwiseProduct(normal_);
    return Vec2<double>(n.norm(), std::atan2(n.y(), n.x()));
  };
  for (double eDeg = -89; eDeg <= 89; eDeg += 0.25) {
    const double e = degToRad(eDeg);
    Mat<double, kBearings, 3> a;
    Mat<double, kBearings, 4> dr, da;  // rx radial, ry radial; rx angular, ry angular
    bool all = true;
    double radius = 0;
    for (int b = 0; b < kBearings && all; ++b) {
      const double beta = 2 * kPi<double> * b / kBearings;
      const Vec3<double> pw = 2000 * Vec3<double>(std::cos(beta) * std::cos(e),
                                                  std::sin(beta) * std::cos(e), std::sin(e));
      Pose<double> pose;
      Vec2<double> px0, px1, px2;
      all = projectExact(sensor_, PoseTransform<double>(pose), pw, &px0) == Visibility::kSeen;
      pose.r.x() = kDelta;
      all =
          all && projectExact(sensor_, PoseTransform<double>(pose), pw, &px1) == Visibility::kSeen;
      pose.r.x() = 0;
      pose.r.y() = kDelta;
      all =
          all && projectExact(sensor_, PoseTransform<double>(pose), pw, &px2) == Visibility::kSeen;
      if (!all) break;
      const Vec2<double> p0 = polarOf(px0), p1 = polarOf(px1), p2 = polarOf(px2);
      a.row(b) << 1, std::cos(p0.y()), std::sin(p0.y());
      dr(b, 0) = (p1.x() - p0.x()) / kDelta;
      dr(b, 1) = (p2.x() - p0.x()) / kDelta;
      da(b, 0) = wrapAngle(p1.y() - p0.y()) / kDelta;
      da(b, 1) = wrapAngle(p2.y() - p0.y()) / kDelta;
      radius += p0.x() / kBearings;
    }
    if (!all) continue;
    const auto qr = a.colPivHouseholderQr();
    Sample s{radius, {}};
    for (int axis = 0; axis < 2; ++axis) {
      const Vec3<double> cr = qr.solve(dr.col(axis));
      const Vec3<double> ca = qr.solve(da.col(axis));
      s.gain.radial[std::size_t(2 * axis)] = float(cr[1]);
      s.gain.radial[std::size_t(2 * axis + 1)] = float(cr[2]);
      s.gain.angular[std::size_t(2 * axis)] = float(ca[1]);
      s.gain.angular[std::size_t(2 * axis + 1)] = float(ca[2]);
    }
    samples.push_back(s);
  }
  std::sort(samples.begin(), samples.end(),
            [](const Sample& p, const Sample& q) { return p.radius < q.radius; });
  const double corner = std::hypot(sensor_.params().width, sensor_.params().height) * normalMax_;
  tiltGain_.assign(std::size_t(std::ceil(corner)) + 1, TiltGain{});
  for (std::size_t r = 0; r < tiltGain_.size() && !samples.empty(); ++r) {
    const auto hi = std::lower_bound(samples.begin(), samples.end(), double(r),
                                     [](const Sample& p, double v) { return p.radius < v; });
    if (hi == samples.begin() || hi == samples.end()) {
      tiltGain_[r] = hi == samples.end() ? samples.back().gain : samples.front().gain;
      continue;
    }
    const Sample& lo = *(hi - 1);
    const float w = float((double(r) - lo.radius) / (hi->radius - lo.radius));
    for (int c = 0; c < 4; ++c) {
      tiltGain_[r].radial[std::size_t(c)] =
          (1 - w) * lo.gain.radial[std::size_t(c)] + w * hi->gain.radial[std::size_t(c)];
      tiltGain_[r].angular[std::size_t(c)] =
          (1 - w) * lo.gain.angular[std::size_t(c)] + w * hi->gain.angular[std::size_t(c)];
    }
  }
}

void Localizer::levelPoints(double rx, double ry) {
  searchImage_.clear();
  const bool level = rx == 0 && ry == 0;
  const float tx = float(rx);
  const float ty = float(ry);
  const int lastBin = int(tiltGain_.size()) - 1;
  for (int i = 0; i < nPoints_; ++i) {
    const float du = float(normal_.x()) * (points_[i].u - float(apexPx_.x()));
    const float dv = float(normal_.y()) * (points_[i].v - float(apexPx_.y()));
    float radius = std::hypot(du, dv);
    float angle = std::atan2(dv, du);
    if (level || lastBin < 0) {
      searchImage_.push(points_[i].u, points_[i].v);
    } else {
      // The tilt's offsets at the level radius, which the first pass estimates.
      const float c = std::cos(angle);
      const float s = std::sin(angle);
      const float seen = radius;
      for (int pass = 0; pass < 2; ++pass) {
        const TiltGain& g =
            tiltGain_[std::size_t(std::clamp(int(std::lround(radius)), 0, lastBin))];
        radius = seen - (tx * (g.radial[0] * c + g.radial[1] * s) +
                         ty * (g.radial[2] * c + g.radial[3] * s));
        if (pass == 1)
          angle -= tx * (g.angular[0] * c + g.angular[1] * s) +
                   ty * (g.angular[2] * c + g.angular[3] * s);
      }
      radius = std::max(radius, 0.0f);
      searchImage_.push(apexPx_.x() + radius * std::cos(angle) / normal_.x(),
                        apexPx_.y() + radius * std::sin(angle) / normal_.y());
    }
    polar_[i] = {radius, angle};
  }
  std::sort(polar_.begin(), polar_.begin() + nPoints_,
            [](const Polar& a, const Polar& b) { return a.radius < b.radius; });
  int j = 0;
  for (int r = 0; r <= kRadiusBins; ++r) {
    while (j < nPoints_ && polar_[std::size_t(j)].radius < float(r)) ++j;
    radiusStart_[std::size_t(r)] = std::uint8_t(j);
  }
}

const Localizer::Polar* Localizer::firstFrom(float r) const {
  const Polar* const last = polar_.data() + nPoints_;
  const Polar* q =
      polar_.data() + radiusStart_[std::size_t(r > 0 ? std::min(r, float(kRadiusBins)) : 0.0f)];
  while (q != last && q->radius < r) ++q;
  return q;
}

bool Localizer::project(double x, double y, double cosRz, double sinRz, const Landmark& l,
                        Vec2<double>* px) const {
  const Vec3<double> d = l.position - Vec3<double>(x, y, base_.grid.z);
  const Vec3<double> cone(cosRz * d.x() + sinRz * d.y(), -sinRz * d.x() + cosRz * d.y(), d.z());
  return projectVirtualCone(sensor_, cone, px) == Visibility::kSeen;
}

Localizer::ModelView Localizer::viewFrom(double x, double y, double rz) const {
  ModelView view;
  view.rz = float(rz);
  view.slots = base_.cellSlots.empty() ? BaseSlots16{} : base_.cellSlots[base_.cells.nearest(x, y)];
  const double c = std::cos(rz);
  const double s = std::sin(rz);
  for (int i = 0; i < kEntryPoints && view.slots.id[std::size_t(i)] < landmarks_.size(); ++i) {
    Vec2<double> px;
    if (!project(x, y, c, s, landmarkOf(view, i), &px)) continue;
    const Vec2<double> n = (px - apexPx_).cwiseProduct(normal_);
    view.radius[i] = float(n.norm());
    view.angle[i] = float(std::atan2(n.y(), n.x()));
    view.seen |= 1u << i;
  }
  return view;
}

// Sampled every 30 degrees; the misplacement varies slowly with the turn, hence the margin.
float Localizer::measureTurnSlack(const ModelView& view, double x, double y) const {
  constexpr int kTurns = 12;
  double worst = 0;
  for (int k = 1; k < kTurns; ++k) {
    const double a = view.rz + k * 2 * kPi<double> / kTurns;
    const double c = std::cos(a);
    const double s = std::sin(a);
    for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
      const int i = std::countr_zero(m);
      Vec2<double> px;
      if (!project(x, y, c, s, landmarkOf(view, i), &px)) continue;
      const double turned = view.angle[i] + imageTurn_ * (a - view.rz);
      const Vec2<double> rigid = view.radius[i] * Vec2<double>(std::cos(turned), std::sin(turned));
      worst = std::max(worst, ((px - apexPx_).cwiseProduct(normal_) - rigid).norm());
    }
  }
  return float(1.1 * worst + 0.1);
}

// Turning the sensor by a about its axis nearly turns the view rigidly about the apex image by
// imageTurn_ a (in the view's units; the camera's tilt and offset from the axis and the
// distortion make the difference, bounded by the view's turnSlack): one projection per
// position then tells, for all its orientations at once, which can score within a bound.
//
// Landmark i (radius ri, angle ai in the view) lands within tau of an extracted point (rj, aj)
// when (ri - rj)^2 + 4 ri rj sin^2(e / 2) <= tau^2, e = ai + imageTurn_ a - aj: for turns a
// within w of imageTurn_ (aj - ai), 2 asin(x) = w, x^2 = (tau^2 - (ri - rj)^2) / (4 ri rj).
// Taking w = 2 x / sqrt(1 - x^2) >= 2 asin(x) keeps every such turn (and a few more) without
// a transcendental function. Counting, per turn, the landmarks that have a point so near tells
// whether the K-th nearest can be; the counts live in bit planes, one bit per turn.
// On x86-64 a clone for CPUs with SSE4.1 and POPCNT (x86-64-v2) rounds (ceil, floor, nearbyint)
// and counts bits in one instruction each instead of a libm call or a bit-twiddling sequence:
// the fine search takes 40 % less. That level has no FMA, so the clone computes exactly what
// the default code does.
// Inlined into the two entry points below (one word for the fine search, which calls it
// thousands of times per frame; up to kMaxTurnWords for the base scan), each compiled twice.
template <int kWords>
[[gnu::always_inline]] inline bool Localizer::turnsWithinWords(const ModelView& view,
                                                               double firstRad, double stepRad,
                                                               int count, std::int32_t boundSq,
                                                               bool circular,
                                                               std::uint64_t* out) const {
  count = std::clamp(count, 0, 64 * kWords);
  const int words = kWords == 1 ? 1 : (count + 63) / 64;
  const auto lastWord = [&](int w) {  // the turns of word w that exist
    const int bits = std::min(64, count - 64 * w);
    return bits == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << bits) - 1;
  };
  std::fill(out, out + words, 0);
  const int seen = std::popcount(view.seen);
  const int k = modelRankOf(view);
  if (k < 1 || k > seen || count == 0) return false;
  if (boundSq >= kMaxDistSq) {
    for (int w = 0; w < words; ++w) out[w] = lastWord(w);
    return true;
  }
  // In the view's units, with slack for the rigid turn and for the fixed point of the entries
  // and the extracted points.
  const float tau =
      float(normalMax_) * (std::sqrt(float(boundSq)) + 2.0f) / kFixedOne + view.turnSlack;
  const float invStep = float(1 / stepRad);
  const float twoPi = 2 * kPi<float>;
  // Turn offsets from the first turn, centred on the range so that one wrap suffices.
  const float centre = float(firstRad + 0.5 * (count - 1) * stepRad);
  const float half = float(0.5 * (count - 1));
  constexpr int kPlanes = 5;  // counters up to 31 >= kEntryPoints
  // Only the words in use are cleared: the fine search calls this with one, thousands of times
  // per frame.
  std::array<std::array<std::uint64_t, kWords>, kPlanes> plane;
  for (auto& pl : plane) std::fill(pl.begin(), pl.begin() + words, 0);
  std::array<std::uint64_t, kWords> near;
  // Sets turns lo..hi (clipped to the range) in `near`.
  const auto mark = [&](int lo, int hi) {
    lo = std::max(lo, 0);
    hi = std::min(hi, count - 1);
    if (kWords == 1) {
      if (lo <= hi)
        near[0] |= (hi - lo == 63 ? ~std::uint64_t(0) : (std::uint64_t(2) << (hi - lo)) - 1) << lo;
      return;
    }
    for (int w = lo >> 6; w <= (hi >> 6) && lo <= hi; ++w) {
      const int a = std::max(lo, 64 * w) - 64 * w;
      const int b = std::min(hi, 64 * w + 63) - 64 * w;
      near[std::size_t(w)] |= (b - a == 63 ? ~std::uint64_t(0) : (std::uint64_t(2) << (b - a)) - 1)
                              << a;
    }
  };
  // Turns of word wd whose count >= c, comparing the bit planes with c from the top bit down.
  const auto atLeast = [&](const auto& planes, int c, int wd) {
    std::uint64_t greater = 0;
    std::uint64_t equal = lastWord(wd);
    for (int p = kPlanes - 1; p >= 0; --p) {
      const std::uint64_t bits = planes[std::size_t(p)][std::size_t(wd)];
      if ((c >> p) & 1) {
        equal &= bits;
      } else {
        greater |= equal & bits;
        equal &= ~bits;
      }
    }
    return (greater | equal) & lastWord(wd);
  };
  std::array<float, kMaxSetPoints> turnLo, turnHi;  // per point of a landmark's band
  // +-1: in float, what the double gave (the difference of two floats, rounded once).
  const float turnSign = float(imageTurn_);
  int missing = 0;  // landmarks with no point near at any turn
  for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
    const int i = std::countr_zero(m);
    const float ri = view.radius[i];
    std::fill(near.begin(), near.begin() + words, 0);
    // The points within tau radially: first each one's range of turns, in a loop of plain
    // arithmetic that the compiler vectorizes (it is most of the base scan's time), then the
    // marks.
    const Polar* const q0 = firstFrom(ri - tau);
    const Polar* const q1 = firstFrom(std::nextafter(ri + tau, INFINITY));  // radius > ri + tau
    const int band = int(q1 - q0);
    const float ai = view.angle[i];
    int wide = 0;
    for (int j = 0; j < band; ++j) {
      const float rq = q0[j].radius;
      const float dr = ri - rq;
      const float x2 = (tau * tau - dr * dr) / (4 * ri * rq);
      wide |= !(x2 < 0.5f);  // w > 2: wider than any range searched (or radii near zero)
      const float w = 2 * std::sqrt(std::max(x2, 0.0f) / (1 - std::min(x2, 0.5f))) * invStep;
      float d = turnSign * (q0[j].angle - ai) - centre;
      d -= twoPi * std::nearbyint(d / twoPi);
      d = d * invStep + half;  // in turns from the first
      turnLo[std::size_t(j)] = std::ceil(d - w);
      turnHi[std::size_t(j)] = std::floor(d + w);
    }
    if (wide != 0) {
      mark(0, count - 1);
    } else {
      for (int j = 0; j < band; ++j) {
        const int lo = int(turnLo[std::size_t(j)]);
        const int hi = int(turnHi[std::size_t(j)]);
        if (lo > hi) continue;
        mark(lo, hi);
        if (circular) {  // the part beyond either end comes round from the other
          if (lo < 0) mark(lo + count, count - 1);
          if (hi > count - 1) mark(0, hi - count);
        }
        if (kWords == 1 && near[0] == lastWord(0)) break;  // every turn has a point near
      }
    }
    // A landmark with no point near at any turn of the range (a range wholly outside it marks
    // nothing): too many of them and no turn can reach the rank.
    std::uint64_t any = 0;
    for (int wd = 0; wd < words; ++wd) any |= near[std::size_t(wd)];
    if (any == 0 && ++missing > seen - k) return false;
    // Add `near` to the per-turn counters: bit b of plane p is bit p of turn b's count.
    for (int wd = 0; wd < words; ++wd) {
      std::uint64_t n = near[std::size_t(wd)];
      for (auto& pl : plane) {
        const std::uint64_t carry = pl[std::size_t(wd)] & n;
        pl[std::size_t(wd)] ^= n, n = carry;
      }
    }
    // A turn whose count cannot reach k with the landmarks left is out; once every turn is,
    // none can be (most positions of a building's base end here, before their last landmarks).
    const int needed = k - std::popcount(m & (m - 1));  // landmarks left after this one
    if (needed >= 2) {
      bool alive = false;
      for (int wd = 0; wd < words && !alive; ++wd) alive = atLeast(plane, needed, wd) != 0;
      if (!alive) return false;
    }
  }
  bool found = false;
  for (int wd = 0; wd < words; ++wd) {
    out[wd] = atLeast(plane, k, wd);
    found |= out[wd] != 0;
  }
  return found;
}

#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)  // ThreadSanitizer cannot run ifuncs
__attribute__((target_clones("arch=x86-64-v2", "default")))
#endif
bool
Localizer::turnsWithin(const ModelView& view, double firstRad, double stepRad, int count,
                       std::int32_t boundSq, bool circular, std::uint64_t* out) const {
  return turnsWithinWords<kMaxTurnWords>(view, firstRad, stepRad, count, boundSq, circular, out);
}

#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)  // ThreadSanitizer cannot run ifuncs
__attribute__((target_clones("arch=x86-64-v2", "default")))
#endif
std::uint64_t
Localizer::turnsWithin(const ModelView& view, double firstRad, double stepRad, int count,
                       std::int32_t boundSq) const {
  std::uint64_t out = 0;
  turnsWithinWords<1>(view, firstRad, stepRad, count, boundSq, false, &out);
  return out;
}

int Localizer::writeRigidTurns(const ModelView& view, int firstTurn, std::uint64_t turns,
                               BaseEntry16* out) const {
  // The view's points as offsets from the apex image, in pixels along u and v per unit of the
  // view, and the bounds of the image in fixed point.
  std::array<float, kEntryPoints> cu{}, cv{};
  for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
    const int i = std::countr_zero(m);
    cu[std::size_t(i)] = view.radius[std::size_t(i)] * std::cos(view.angle[std::size_t(i)]);
    cv[std::size_t(i)] = view.radius[std::size_t(i)] * std::sin(view.angle[std::size_t(i)]);
  }
  const float su = float(kFixedOne / normal_.x());
  const float sv = float(kFixedOne / normal_.y());
  const float u0 = float(apexPx_.x() * kFixedOne) + 0.5f;
  const float v0 = float(apexPx_.y() * kFixedOne) + 0.5f;
  const float maxU = float((sensor_.params().width - 1) * kFixedOne);
  const float maxV = float((sensor_.params().height - 1) * kFixedOne);
  int n = 0;
  for (; turns != 0; turns &= turns - 1, ++n) {
    const auto [c, s] = baseTurns_[std::size_t(firstTurn + std::countr_zero(turns))];
    BaseEntry16& e = out[n];
    e = BaseEntry16{};
    for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
      const std::size_t i = std::size_t(std::countr_zero(m));
      const float u = u0 + su * (c * cu[i] - s * cv[i]);
      const float v = v0 + sv * (s * cu[i] + c * cv[i]);
      if (u >= 0.5f && v >= 0.5f && u <= maxU + 0.5f && v <= maxV + 0.5f)
        e.p[i] = {std::int16_t(u), std::int16_t(v)};
    }
  }
  return n;
}

int Localizer::writeTurns(const Candidate& cand, const ModelView& view, double firstRad,
                          double stepRad, std::uint64_t turns, BaseEntry16* out) const {
  // The same bounds as the base: a point off the image is not seen.
  const double maxU = sensor_.params().width - 1;
  const double maxV = sensor_.params().height - 1;
  int n = 0;
  for (; turns != 0; turns &= turns - 1, ++n) {
    const double rz = view.rz + firstRad + std::countr_zero(turns) * stepRad;
    const double c = std::cos(rz);
    const double s = std::sin(rz);
    BaseEntry16& e = out[n];
    e = BaseEntry16{};
    for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
      const int i = std::countr_zero(m);
      Vec2<double> px;
      // quantizePoint inlined (the search's inner loop): the range is checked here.
      if (project(cand.x, cand.y, c, s, landmarkOf(view, i), &px) && px.x() >= 0 && px.y() >= 0 &&
          px.x() <= maxU && px.y() <= maxV)
        e.p[i] = {std::int16_t(px.x() * kFixedOne + 0.5), std::int16_t(px.y() * kFixedOne + 0.5)};
    }
  }
  return n;
}

// Branch and bound: a candidate's turns are scored only where the filter lets them beat the
// best so far. The result is that of scoring every pose.
Localizer::Hypothesis Localizer::bestOf(const Candidate* candidates, int n, const ModelView* views,
                                        double rz, const SearchGrid& grid, std::int32_t boundSq,
                                        BaseEntry16* entries) const {
  const GridShape shape(grid);
  const double stepRad = degToRad(grid.yawStepDeg);
  const double firstRad = rz - shape.nYaw * stepRad;
  ScanParams sp;
  sp.modelRank = config_.modelRank;
  sp.imageRank = std::min(config_.imageRank, searchImage_.size());
  Hypothesis best;
  for (int c = 0; c < n; ++c) {
    const std::int32_t bound = std::min({boundSq, best.scoreSq - 1, kMaxDistSq});
    if (bound < 0) break;
    const Candidate& cand = candidates[c];
    const std::uint64_t turns =
        turnsWithin(views[cand.view], firstRad, stepRad, shape.yaws(), bound);
    if (turns == 0) continue;
    sp.modelRank = modelRankOf(views[cand.view]);
    const int count = writeTurns(cand, views[cand.view], firstRad, stepRad, turns, entries);
    sp.maxScoreSq = bound;
    const ScanResult scan = kernel_->scan({entries, std::size_t(count)}, searchImage_.view(), sp);
    if (scan.count == 0) continue;
    std::uint64_t t = turns;  // the entry-th set bit is the turn
    for (int e = 0; e < scan.best[0].entry; ++e) t &= t - 1;
    best = {cand.x, cand.y, firstRad + std::countr_zero(t) * stepRad, scan.best[0].scoreSq};
  }
  return best;
}

// Turning a view rigidly about the apex image keeps each landmark's distance from it, and two
// points are at least as far apart as their distances from the apex differ: so the K-th
// smallest, over the view's landmarks, of the difference to the nearest extracted point's
// bounds h_K(model -> image) from below at every turn (less the fixed point's rounding).
std::int32_t Localizer::radialBoundSq(const ModelView& view, int k) const {
  std::array<float, kEntryPoints> gap;
  int n = 0;
  const Polar* const first = polar_.data();
  const Polar* const last = first + nPoints_;
  for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
    const float r = view.radius[std::size_t(std::countr_zero(m))];
    const Polar* q = firstFrom(r);
    float g = INFINITY;
    if (q != last) g = q->radius - r;
    if (q != first) g = std::min(g, r - (q - 1)->radius);
    gap[std::size_t(n++)] = g;
  }
  if (k < 1 || k > n) return kNoMatchSq;
  std::nth_element(gap.begin(), gap.begin() + (k - 1), gap.begin() + n);
  const float px = gap[std::size_t(k - 1)] / float(normalMax_) - 2.0f / kFixedOne;
  if (!(px > 0)) return 0;
  const float q = std::min(px * kFixedOne, 46340.0f);
  return std::int32_t(q * q);
}

// The base scan, rotation-invariant: each position is stored once, at rz = 0; the filter of
// turnsWithin tells at which of its turns the landmarks can score within the bound, and only
// those are projected and scored. Per position, the best turn of each sector goes in the list.
// With a runner, the positions are split into interleaved shares, each scanned into a list of
// its own; the lists merged by score, then by the order one pass takes them in, make the list
// that one pass makes: a share only leaves out windows that its own list, or another's full
// one, already has kMaxWindows better than.
int Localizer::selectWindows(std::span<Hypothesis, kMaxWindows> windows) {
  const int cap = std::clamp(config_.windows, 1, kMaxWindows);
  const double stepRad = base_.grid.orientationStep();
  ScanParams sp;
  sp.modelRank = config_.modelRank;
  sp.imageRank = std::min(config_.imageRank, searchImage_.size());
  // Best first: the positions by a bound on their score at any turn, so that the list fills
  // with good windows early and the rest are passed over once their bound exceeds its worst.
  for (std::size_t pos = 0; pos < baseViews_.size(); ++pos)
    positionOrder_[pos] = {radialBoundSq(baseViews_[pos], modelRankOf(baseViews_[pos])),
                           std::int32_t(pos)};
  std::sort(positionOrder_.begin(), positionOrder_.end());
  const int shares = int(scanShares_.size());
  sharedBoundSq_.store(kMaxDistSq, std::memory_order_relaxed);
  boundCount_ = 0;
  if (shares == 1) {
    scanShare(0, 1);
  } else {
    runner_->run(
        [](void* self, int share) {
          auto* loc = static_cast<Localizer*>(self);
          loc->scanShare(share, int(loc->scanShares_.size()));
        },
        this);
  }
  int found = 0;
  for (const ScanShare& share : scanShares_)
    for (int w = 0; w < share.n; ++w) merged_[std::size_t(found++)] = share.windows[std::size_t(w)];
  for (int w = 1; w < found; ++w)  // insertion sort: no buffer from the heap
    for (int v = w; v > 0 && (merged_[v - 1].scoreSq > merged_[v].scoreSq ||
                              (merged_[v - 1].scoreSq == merged_[v].scoreSq &&
                               merged_[v - 1].order > merged_[v].order));
         --v)
      std::swap(merged_[std::size_t(v - 1)], merged_[std::size_t(v)]);
  const int n = std::min(found, cap);
  for (int w = 0; w < n; ++w) windows[std::size_t(w)] = merged_[std::size_t(w)];
  // The fine search starts from each window's score: that of its projection (the best of the
  // turns about the rigid one's best), not of the rigid turn, which may be lower by up to the
  // turn slack.
  sp.maxScoreSq = kMaxDistSq;
  constexpr int kRescoreTurns = 3;
  for (int w = 0; w < n; ++w) {
    const ModelView& view = baseViews_[base_.grid.nearest(windows[w].x, windows[w].y)];
    const Candidate cand{0, windows[w].x, windows[w].y};
    sp.modelRank = modelRankOf(view);
    const int m = writeTurns(cand, view, windows[w].rz - kRescoreTurns * stepRad, stepRad,
                             (std::uint64_t(1) << (2 * kRescoreTurns + 1)) - 1, entries_.data());
    const ScanResult scan =
        kernel_->scan({entries_.data(), std::size_t(m)}, searchImage_.view(), sp);
    if (scan.count == 0) {
      windows[w].scoreSq = kMaxDistSq;
      continue;
    }
    windows[w].scoreSq = scan.best[0].scoreSq;
    windows[w].rz += (scan.best[0].entry - kRescoreTurns) * stepRad;
  }
  for (int w = 1; w < n; ++w)  // insertion sort: stable, and no buffer from the heap
    for (int v = w; v > 0 && windows[v - 1].scoreSq > windows[v].scoreSq; --v)
      std::swap(windows[v - 1], windows[v]);
  return n;
}

void Localizer::scanShare(int share, int shares) {
  constexpr int kMaxSectors = 64;
  const int cap = std::clamp(config_.windows, 1, kMaxWindows);
  const int turns = base_.grid.orientations;
  const int sectors = std::clamp(config_.orientationSectors, 1, std::min(turns, kMaxSectors));
  const double stepRad = base_.grid.orientationStep();
  const double sameWindowRad = degToRad(config_.fine.yawHalfDeg);
  ScanShare& out = scanShares_[std::size_t(share)];
  std::span<Window, kMaxWindows> windows(out.windows);
  ScanParams sp;
  sp.modelRank = config_.modelRank;
  sp.imageRank = std::min(config_.imageRank, searchImage_.size());
  std::array<Hypothesis, kMaxSectors> sectorBest;
  std::array<std::uint64_t, kMaxTurnWords> mask;
  int n = 0;
  for (std::size_t k = std::size_t(share); k < positionOrder_.size(); k += std::size_t(shares)) {
    const auto [lowerSq, position] = positionOrder_[k];
    const std::size_t pos = std::size_t(position);
    const ModelView& view = baseViews_[pos];
    // Once the list is full, only turns that would get in are worth scoring; nor those above
    // another share's full list.
    const std::int32_t bound = std::min(n == cap ? windows[cap - 1].scoreSq - 1 : kMaxDistSq,
                                        sharedBoundSq_.load(std::memory_order_relaxed));
    if (bound < 0 || lowerSq > bound) break;
    const Pose<double> at = base_.grid.pose(pos);
    sp.modelRank = modelRankOf(view);
    std::fill(sectorBest.begin(), sectorBest.begin() + sectors, Hypothesis{});
    for (int first = 0; first < turns; first += kMaxTurns) {
      const int count = std::min(kMaxTurns, turns - first);
      if (!turnsWithin(view, first * stepRad, stepRad, count, bound, count == turns, mask.data()))
        continue;
      // Chunks of one word and one sector.
      for (int t = 0; t < count;) {
        const int turn = first + t;
        const int sector = int(std::int64_t(turn) * sectors / turns);
        const int sectorEnd = int((std::int64_t(sector + 1) * turns + sectors - 1) / sectors);
        const int end = std::min({count, sectorEnd - first, (t / 64 + 1) * 64});
        const int bits = end - t;
        std::uint64_t chunk = mask[std::size_t(t / 64)] >> (t % 64);
        if (bits < 64) chunk &= (std::uint64_t(1) << bits) - 1;
        Hypothesis& best = sectorBest[std::size_t(sector)];
        sp.maxScoreSq = std::min(bound, best.scoreSq == kNoMatchSq ? kMaxDistSq : best.scoreSq - 1);
        if (chunk != 0 && sp.maxScoreSq >= 0) {
          const int m = writeRigidTurns(view, turn, chunk, out.entries.data());
          const ScanResult scan =
              kernel_->scan({out.entries.data(), std::size_t(m)}, searchImage_.view(), sp);
          if (scan.count > 0) {
            std::uint64_t c = chunk;  // the entry-th set bit is the turn
            for (int e = 0; e < scan.best[0].entry; ++e) c &= c - 1;
            best = {at.t.x(), at.t.y(), (turn + std::countr_zero(c)) * stepRad,
                    scan.best[0].scoreSq};
          }
        }
        t = end;
      }
    }
    for (int sector = 0; sector < sectors; ++sector) {
      Window w;
      static_cast<Hypothesis&>(w) = sectorBest[std::size_t(sector)];
      w.order = std::int32_t(k) * kMaxSectors + sector;
      if (w.scoreSq == kNoMatchSq || (n == cap && w.scoreSq >= windows[cap - 1].scoreSq)) continue;
      // A minimum at a sector boundary shows in both sectors: keep the better one only.
      n = insertDistinct(std::span<Window>(windows), n, cap, w, [&](const Window& a) {
        return a.x == w.x && a.y == w.y && std::abs(wrapAngle(a.rz - w.rz)) < sameWindowRad;
      });
    }
    // This position's windows are final now: their scores, with every share's, bound the
    // scans once there are cap of them.
    if (shares > 1) {
      const std::lock_guard lock(boundMutex_);
      for (int w = 0; w < n; ++w)
        if (windows[w].x == at.t.x() && windows[w].y == at.t.y())
          boundCount_ = insertSorted(std::span<std::int32_t>(boundScores_), boundCount_, cap,
                                     windows[w].scoreSq);
      if (boundCount_ == cap)
        sharedBoundSq_.store(boundScores_[std::size_t(cap - 1)], std::memory_order_relaxed);
    }
  }
  out.n = n;
}

int Localizer::latticeIndex(double x, double y) const {
  // Clamped before the conversion: a pose far off the lattice (or not finite) must not
  // overflow the int.
  const auto index = [&](double v, double origin, int n) {
    const double k = std::round((v - origin) / config_.fine.stepMm);
    return int(std::clamp(std::isfinite(k) ? k : 0.0, 0.0, double(n - 1)));
  };
  return index(x, latticeX0_, latticeNx_) * latticeNy_ + index(y, latticeY0_, latticeNy_);
}

// About a window's pose: the lattice positions within the fine grid, at its orientations. The
// window's own pose is among them, so nothing worse than its score (plus the virtual model's
// difference from the base's exact one) needs scoring.
Localizer::Hypothesis Localizer::fineSearch(const Hypothesis& window, std::int32_t boundSq,
                                            Candidate* candidates, BaseEntry16* entries) const {
  const GridShape shape(config_.fine);
  const int ci = latticeIndex(window.x, window.y);
  const int i0 = ci / latticeNy_;
  const int j0 = ci % latticeNy_;
  int n = 0;
  for (int i = std::max(i0 - shape.n, 0); i <= std::min(i0 + shape.n, latticeNx_ - 1); ++i)
    for (int j = std::max(j0 - shape.n, 0); j <= std::min(j0 + shape.n, latticeNy_ - 1); ++j)
      candidates[n++] = {i * latticeNy_ + j, latticeX0_ + i * config_.fine.stepMm,
                         latticeY0_ + j * config_.fine.stepMm};
  return bestOf(candidates, n, lattice_.data(), window.rz, config_.fine,
                std::min(boundSq, widenedSq(window.scoreSq, kModelSlackPx)), entries);
}

// With a runner, the windows' fine searches run in interleaved shares first, each within ratio
// of the best score the windows before it have found so far (a bound above the one a single
// pass would use there, so each finds what that pass would, when that pass finds anything);
// then the pass below takes their results in order instead of searching.
int Localizer::searchWindows(std::span<const Hypothesis> windows, double ratio,
                             std::span<Hypothesis, kMaxWindows> hyps) {
  const int verify = std::clamp(config_.verify, 1, kMaxWindows);
  const double sameRad = degToRad(2 * config_.fine.yawStepDeg);
  const int shares = int(scanShares_.size());
  const int count = int(std::min(windows.size(), std::size_t(kMaxWindows)));
  if (shares > 1) {
    for (int w = 0; w < count; ++w) fineDone_[std::size_t(w)].store(false);
    fineWindows_ = windows.first(std::size_t(count));
    fineRatio_ = ratio;
    runner_->run([](void* self, int share) { static_cast<Localizer*>(self)->fineShare(share); },
                 this);
  }
  int n = 0;
  for (int w = 0; w < count; ++w) {
    // Only what would get into the list needs to be found.
    std::int32_t boundSq = n == verify ? hyps[verify - 1].scoreSq - 1 : kMaxDistSq;
    if (n > 0) boundSq = std::min(boundSq, scaledSq(hyps[0].scoreSq, ratio));
    Hypothesis h;
    if (shares == 1) {
      h = fineSearch(windows[std::size_t(w)], boundSq, candidates_.data(), entries_.data());
    } else if (fineFound_[std::size_t(w)].scoreSq <= boundSq) {
      h = fineFound_[std::size_t(w)];
    }
    if (h.scoreSq == kNoMatchSq) continue;
    // Neighbouring windows often lead to one pose: keep it once, the better.
    n = insertDistinct(std::span<Hypothesis>(hyps), n, verify, h, [&](const Hypothesis& a) {
      return std::hypot(a.x - h.x, a.y - h.y) <= config_.fine.stepMm &&
             std::abs(wrapAngle(a.rz - h.rz)) <= sameRad;
    });
  }
  // Those found before a better one set the bound.
  while (n > 0 && hyps[n - 1].scoreSq > scaledSq(hyps[0].scoreSq, ratio)) --n;
  return n;
}

void Localizer::fineShare(int share) {
  ScanShare& own = scanShares_[std::size_t(share)];
  const int count = int(fineWindows_.size());
  for (int w = share; w < count; w += int(scanShares_.size())) {
    std::int32_t bestSq = kNoMatchSq;
    for (int v = 0; v < w; ++v)
      if (fineDone_[std::size_t(v)].load(std::memory_order_acquire))
        bestSq = std::min(bestSq, fineFound_[std::size_t(v)].scoreSq);
    const std::int32_t boundSq = bestSq == kNoMatchSq ? kMaxDistSq : scaledSq(bestSq, fineRatio_);
    fineFound_[std::size_t(w)] = fineSearch(fineWindows_[std::size_t(w)], boundSq,
                                            own.candidates.data(), own.entries.data());
    fineDone_[std::size_t(w)].store(true, std::memory_order_release);
  }
}

Localizer::Hypothesis Localizer::refine(const Hypothesis& start) {
  Hypothesis best = start;
  for (const SearchGrid& stage : kRefineStages) {
    const GridShape shape(stage);
    int n = 0;
    for (int ix = -shape.n; ix <= shape.n; ++ix)
      for (int iy = -shape.n; iy <= shape.n; ++iy, ++n) {
        const double x = best.x + ix * stage.stepMm;
        const double y = best.y + iy * stage.stepMm;
        views_[n] = viewFrom(x, y, best.rz);
        views_[n].turnSlack = maxTurnSlack_;
        candidates_[n] = {n, x, y};
      }
    // The centre pose is among the samples; from other approximations, though.
    const Hypothesis h = bestOf(candidates_.data(), n, views_.data(), 0, stage,
                                widenedSq(best.scoreSq, kModelSlackPx), entries_.data());
    if (h.scoreSq != kNoMatchSq) best = {h.x, h.y, best.rz + h.rz, h.scoreSq};
  }
  return best;
}

bool Localizer::solveFrom(const Pose<double>& start, LocalizeResult* result) const {
  Pose<double> pose = start;
  // Match, solve, and match again from the solution: landmarks too far off at the start to be
  // matched come in on the later rounds. The gate narrows geometrically from the start gate to
  // the match gate, which the last two rounds keep.
  constexpr int kRounds = 4;
  for (int round = 0; round < kRounds; ++round) {
    const bool narrowing = round < kRounds - 2;
    const double gatePx =
        narrowing ? config_.startGatePx * std::pow(config_.matchGatePx / config_.startGatePx,
                                                   double(round) / (kRounds - 2))
                  : config_.matchGatePx;
    const std::int32_t gateSq = pixelsToDistSq(gatePx);
    std::array<Point16, kEntryPoints> model;
    model.fill(kNotSeen);
    const PoseTransform<double> tf(pose);
    // The landmarks the base expects near the pose.
    const ModelView& near = viewNear(pose.t.x(), pose.t.y());
    const int slots = near.slots.count();
    for (int i = 0; i < slots; ++i) {
      Vec2<double> px;
      if (projectExact(sensor_, tf, landmarkOf(near, i).position, &px) == Visibility::kSeen)
        quantizePoint(px.x(), px.y(), &model[i]);
    }
    std::array<ModelMatch, kEntryPoints> matches;
    matchModelPoints(PointSet16{model.data(), kEntryPoints}, image_.view(), matches);
    std::array<Correspondence, kEntryPoints> corr;
    int n = 0;
    for (int i = 0; i < slots; ++i) {
      const ModelMatch& m = matches[i];
      if (m.image < 0 || !m.mutual || m.distSq > gateSq) continue;
      corr[n++] = {Vec2<double>(points_[m.image].u, points_[m.image].v),
                   landmarkOf(near, i).position};
    }
    // Six matches (twelve residuals) let a round move towards the pose; a trusted one needs the
    // solver's minimum.
    if (n < (narrowing ? 6 : config_.solver.minInliers)) {
      result->status = LocalizeStatus::kTooFewPoints;
      return false;
    }
    const PoseSolution sol = solver_.solve(std::span<const Correspondence>(corr.data(), n), pose);
    result->pose = sol.pose;
    result->covariance = sol.covariance;
    result->rmsPx = sol.rmsPx;
    result->inliers = sol.inliers;
    result->valid = sol.valid;
    result->status = statusOf(sol.rejection);
    // A round from a rough start may stop short (iteration limit, too few inliers) yet land
    // near the pose: matching again from there is what the next round is for. Only the last
    // round's verdict counts, and a run-away round ends it.
    if (sol.rejection == PoseRejection::kDiverged) return false;
    if (round == kRounds - 1) return sol.valid;
    pose = sol.pose;
  }
  return false;
}

int Localizer::nearMisses(const Pose<double>& pose) const {
  const PoseTransform<double> tf(pose);
  const double inner = config_.matchGatePx * config_.matchGatePx;
  const double outer = 9 * inner;
  int misses = 0;
  const ModelView& near = viewNear(pose.t.x(), pose.t.y());
  for (int i = 0; i < near.slots.count(); ++i) {
    Vec2<double> px;
    if (projectExact(sensor_, tf, landmarkOf(near, i).position, &px) != Visibility::kSeen) continue;
    double nearest = outer;
    for (int j = 0; j < nPoints_; ++j)
      nearest = std::min(nearest, (Vec2<double>(points_[j].u, points_[j].v) - px).squaredNorm());
    if (nearest > inner && nearest < outer) ++misses;
  }
  return misses;
}

namespace {

constexpr int kBearingBins = 360;  // a degree each
constexpr double kBinRad = 2 * kPi<double> / kBearingBins;
constexpr double kBearingClearanceMm = 250;  // no sensor position this close to a landmark
constexpr int kMinBearingPairs = 6;
constexpr double kBearingRoundGatePx = 40;

int bearingBin(double angle) {
  int b = int(std::floor(angle / kBinRad)) % kBearingBins;
  return b < 0 ? b + kBearingBins : b;
}

}  // namespace

int Localizer::scoreBearings(int cell, int reach, double* turn) {
  // Each pair (landmark i, point j) votes for the turn that puts the landmark's image angle on
  // the point's; the score of a turn is the number of distinct landmarks voting within `reach`
  // bins of it, bounded by the number of distinct points among those votes (so that landmarks
  // crowded in one direction, as seen from near a wall, do not all count on one point).
  const ModelView& view = lattice_[size_t(cell)];
  int touched = 0;
  for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
    const int i = std::countr_zero(m);
    for (int j = 0; j < nPoints_; ++j) {
      const int b = bearingBin(polar_[j].angle - view.angle[i]);
      if (bearingMask_[b] == 0) bearingTouched_[touched++] = std::uint16_t(b);
      bearingMask_[b] |= std::uint16_t(1u << i);
      bearingPoints_[b] |= std::uint64_t(1) << j;
    }
  }
  int bestScore = 0;
  int bestBin = 0;
  for (int t = 0; t < touched; ++t) {
    const int b = bearingTouched_[t];
    std::uint32_t landmarks = 0;
    std::uint64_t points = 0;
    for (int d = -reach; d <= reach; ++d) {
      const int k = (b + d + kBearingBins) % kBearingBins;
      landmarks |= bearingMask_[k];
      points |= bearingPoints_[k];
    }
    const int score = std::min(std::popcount(landmarks), std::popcount(points));
    if (score > bestScore) {
      bestScore = score;
      bestBin = b;
    }
  }
  for (int t = 0; t < touched; ++t) {
    bearingMask_[bearingTouched_[t]] = 0;
    bearingPoints_[bearingTouched_[t]] = 0;
  }
  *turn = (bestBin + 0.5) * kBinRad;
  return bestScore;
}

int Localizer::bearingCandidates(std::span<BearingCandidate, kMaxBearingCandidates> out) {
  // The angle of a landmark's image about the apex image is its bearing from the sensor, which
  // neither the height nor a few degrees of tilt change much (a tilt tau moves a landmark seen
  // at elevation e by about tau tan e). Coarse first: every other lattice position, with the
  // tolerance widened by what half a coarse step does to the bearing of a landmark 2 m away
  // and more; then the fine positions about each coarse candidate.
  const double tolDeg = config_.bearingToleranceDeg;
  const int fineReach = std::max(1, int(std::lround(tolDeg)));
  const int coarseReach = fineReach + 2;
  const double minApartSq = config_.bearingApartMm * config_.bearingApartMm;
  const int want = std::clamp(config_.bearingVerify, 1, kMaxBearingCandidates);
  const auto cellAt = [&](int i, int j) { return i * latticeNy_ + j; };
  const auto candidateAt = [&](int i, int j, double turn, int score) {
    return BearingCandidate{latticeX0_ + i * config_.fine.stepMm,
                            latticeY0_ + j * config_.fine.stepMm, turn, score};
  };
  // Positions where the sensor can be: the base's floor area, and not at a landmark (a target
  // hangs on a wall).
  const BaseGrid& g = base_.grid;
  const auto onFloor = [&](int i, int j) {
    const double x = latticeX0_ + i * config_.fine.stepMm;
    const double y = latticeY0_ + j * config_.fine.stepMm;
    if (x < g.x0 - 1e-9 || y < g.y0 - 1e-9 || x > g.x0 + (g.nx - 1) * g.step + 1e-9 ||
        y > g.y0 + (g.ny - 1) * g.step + 1e-9)
      return false;
    const ModelView& near = lattice_[size_t(cellAt(i, j))];
    for (int l = 0; l < near.slots.count(); ++l)
      if ((landmarkOf(near, l).position.head<2>() - Vec2<double>(x, y)).squaredNorm() <
          kBearingClearanceMm * kBearingClearanceMm)
        return false;
    return true;
  };
  int n = 0;
  for (int i = 0; i < latticeNx_; i += 2)
    for (int j = 0; j < latticeNy_; j += 2) {
      if (std::popcount(lattice_[size_t(cellAt(i, j))].seen) < config_.solver.minInliers ||
          !onFloor(i, j))
        continue;
      double turn = 0;
      const int score = scoreBearings(cellAt(i, j), coarseReach, &turn);
      if (score < config_.solver.minInliers) continue;
      const BearingCandidate cand = candidateAt(i, j, turn, score);
      // One candidate per neighbourhood: a better one replaces the one near it.
      int nearIndex = -1;
      for (int k = 0; k < n && nearIndex < 0; ++k)
        if (Vec2<double>(out[k].x - cand.x, out[k].y - cand.y).squaredNorm() < minApartSq)
          nearIndex = k;
      if (nearIndex >= 0) {
        if (out[nearIndex].score >= cand.score) continue;
        for (int k = nearIndex; k + 1 < n; ++k) out[k] = out[k + 1];
        --n;
      }
      int at = n;
      while (at > 0 && out[at - 1].score < cand.score) --at;
      if (at >= want) continue;
      for (int k = std::min(n, want - 1); k > at; --k) out[k] = out[k - 1];
      out[at] = cand;
      n = std::min(n + 1, want);
    }
  // Fine: the best lattice position within a coarse step and a half of each.
  for (int k = 0; k < n; ++k) {
    const double step = config_.fine.stepMm;
    const int ci = int(std::lround((out[k].x - latticeX0_) / step));
    const int cj = int(std::lround((out[k].y - latticeY0_) / step));
    BearingCandidate best{out[k].x, out[k].y, out[k].turn, 0};
    for (int i = std::max(0, ci - 2); i <= std::min(latticeNx_ - 1, ci + 2); ++i)
      for (int j = std::max(0, cj - 2); j <= std::min(latticeNy_ - 1, cj + 2); ++j) {
        if (!onFloor(i, j)) continue;
        double turn = 0;
        const int score = scoreBearings(cellAt(i, j), fineReach, &turn);
        if (score > best.score) best = candidateAt(i, j, turn, score);
      }
    out[k] = best;
  }
  // Two coarse candidates may refine to one position.
  int kept = 0;
  for (int k = 0; k < n; ++k) {
    bool twin = false;
    for (int q = 0; q < kept && !twin; ++q)
      twin = Vec2<double>(out[q].x - out[k].x, out[q].y - out[k].y).squaredNorm() < 1;
    if (!twin) out[kept++] = out[k];
  }
  return kept;
}

bool Localizer::solveFromBearings(const BearingCandidate& cand, Pose<double>* pose) const {
  // Each seen landmark paired with the point nearest in angle to its turned image within the
  // tolerance, when no other landmark is nearer to that point; then a 6-DOF solve from the
  // level pose at the base height, with a loss wide enough for the radial offsets of a tilted
  // or raised sensor. solveFrom then matches and judges from its result.
  const ModelView& view = lattice_[size_t(latticeIndex(cand.x, cand.y))];
  // The scoring's window (its reach plus half a bin), then again about the mean turn of the
  // pairs found, which the bin only approximates.
  const double tolerance = (std::max(1.0, std::round(config_.bearingToleranceDeg)) + 0.5) * kBinRad;
  std::array<int, kEntryPoints> pointOf;
  std::array<double, kEntryPoints> offBy{};
  double turn = cand.turn;
  for (int pass = 0; pass < 2; ++pass) {
    pointOf.fill(-1);
    double sumOff = 0;
    int paired = 0;
    for (std::uint32_t m = view.seen; m != 0; m &= m - 1) {
      const int i = std::countr_zero(m);
      double best = tolerance;
      double signedBest = 0;
      for (int j = 0; j < nPoints_; ++j) {
        const double off = wrapAngle(polar_[j].angle - view.angle[i] - turn);
        if (std::abs(off) <= best) {
          best = std::abs(off);
          signedBest = off;
          pointOf[i] = j;
        }
      }
      offBy[i] = best;
      if (pointOf[i] >= 0) {
        sumOff += signedBest;
        ++paired;
      }
    }
    if (paired > 0) turn += sumOff / paired;
  }
  std::array<Correspondence, kEntryPoints> corr;
  int n = 0;
  const int slots = view.slots.count();
  for (int i = 0; i < slots; ++i) {
    const int j = pointOf[i];
    if (j < 0) continue;
    bool mutual = true;
    for (int k = 0; k < slots && mutual; ++k)
      if (k != i && pointOf[k] == j && offBy[k] < offBy[i]) mutual = false;
    if (!mutual) continue;
    const float angle = polar_[j].angle;
    const float radius = polar_[j].radius;
    const Vec2<double> px(apexPx_.x() + radius * std::cos(angle) / normal_.x(),
                          apexPx_.y() + radius * std::sin(angle) / normal_.y());
    corr[n++] = {px, landmarkOf(view, i).position};
  }
  // Six pairs make twelve residuals for the six unknowns with room to spare; solveFrom asks
  // for the solver's minimum before it trusts anything.
  if (n < kMinBearingPairs) return false;
  Pose<double> start;
  start.t << cand.x, cand.y, base_.grid.z;
  start.r << 0, 0, imageTurn_ * turn;
  PoseSolution sol = bearingSolver_.solve(std::span<const Correspondence>(corr.data(), n), start);
  // One wide round by position: a wrong bearing pair can leave the first solve tens of
  // millimetres off, beyond solveFrom's start gate.
  if (sol.rejection != PoseRejection::kDiverged && sol.pose.t.allFinite()) {
    const PoseTransform<double> tf(sol.pose);
    const ModelView& near = viewNear(sol.pose.t.x(), sol.pose.t.y());
    n = 0;
    for (int i = 0; i < near.slots.count(); ++i) {
      const Vec3<double>& position = landmarkOf(near, i).position;
      Vec2<double> px;
      if (projectExact(sensor_, tf, position, &px) != Visibility::kSeen) continue;
      int nearest = -1;
      double best = kBearingRoundGatePx * kBearingRoundGatePx;
      for (int j = 0; j < nPoints_; ++j) {
        const double d = (Vec2<double>(points_[j].u, points_[j].v) - px).squaredNorm();
        if (d < best) {
          best = d;
          nearest = j;
        }
      }
      if (nearest >= 0)
        corr[n++] = {Vec2<double>(points_[nearest].u, points_[nearest].v), position};
    }
    if (n >= kMinBearingPairs)
      sol = bearingSolver_.solve(std::span<const Correspondence>(corr.data(), n), sol.pose);
  }
  if (sol.rejection == PoseRejection::kDiverged || !sol.pose.t.allFinite()) return false;
  *pose = sol.pose;
  return true;
}

LocalizeResult Localizer::locate(const ImageView& frame, const Pose<double>* prior) {
  const bool both = config_.dimFallback;
  LandmarkExtractor* first = both && dimFirst_ ? &dimExtractor_ : &extractor_;
  LandmarkExtractor* second = first == &extractor_ ? &dimExtractor_ : &extractor_;
  LocalizeResult r = locateWith(first, frame, prior);
  if (r.valid || r.status == LocalizeStatus::kBadFrame || !both) {
    if (r.valid) dimFirst_ = first == &dimExtractor_;
    return r;
  }
  LocalizeResult again = locateWith(second, frame, prior);
  again.extractUs += r.extractUs;
  again.searchUs += r.searchUs;
  again.refineUs += r.refineUs;
  again.solveUs += r.solveUs;
  again.scanUs += r.scanUs;
  if (again.valid) {
    dimFirst_ = second == &dimExtractor_;
    return again;
  }
  // Neither trusted: the reason of the extraction that suits the frame (more points found).
  return again.extracted > r.extracted ? again : r;
}

LocalizeResult Localizer::locateWith(LandmarkExtractor* extractor, const ImageView& frame,
                                     const Pose<double>* prior) {
  LocalizeResult r;
  r.dim = extractor == &dimExtractor_;
  auto t0 = Clock::now();
  nPoints_ = extractor->extract(frame, points_);
  r.extractUs = microsSince(t0);
  if (nPoints_ < 0) {
    nPoints_ = 0;
    r.status = LocalizeStatus::kBadFrame;
    return r;
  }
  return locateFromPoints(r, prior);
}

LocalizeResult Localizer::locatePoints(std::span<const ImagePoint> points,
                                       const Pose<double>* prior) {
  nPoints_ = int(std::min(points.size(), points_.size()));
  std::copy_n(points.begin(), nPoints_, points_.begin());
  return locateFromPoints(LocalizeResult{}, prior);
}

LocalizeResult Localizer::locateFromPoints(LocalizeResult r, const Pose<double>* prior) {
  r.extracted = nPoints_;
  image_.clear();
  for (int i = 0; i < nPoints_; ++i) image_.push(points_[i].u, points_[i].v);
  if (nPoints_ < config_.minPoints) {
    r.status = LocalizeStatus::kTooFewPoints;
    return r;
  }
  auto t0 = Clock::now();

  if (prior != nullptr) {
    LocalizeResult tr = r;
    const bool ok = solveFrom(*prior, &tr);
    tr.solveUs = microsSince(t0);
    if (ok && (tr.pose.t - prior->t).norm() <= config_.trackMaxStepMm) {
      tr.tracked = true;
      return tr;
    }
  }

  // Global search: the base scan gives candidate windows; each is searched finely; the best
  // hypotheses are refined and solved in turn. The Hausdorff score ranks them, the solve decides
  // (a pose explaining more landmarks, then a lower RMS, wins). Once a pose is trusted, the
  // hypotheses scoring beyond the ambiguity ratio of the best are not tried: so the first pass
  // searches only for those within it, and only when none is trusted does a second pass search
  // for the rest. Two trusted poses far apart that explain about as many landmarks are
  // ambiguous.
  const auto searchStart = Clock::now();
  const auto overBudget = [&] {
    return config_.searchBudgetMs > 0 && microsSince(searchStart) > 1000 * config_.searchBudgetMs;
  };
  LocalizeResult best = r;
  LocalizeResult runnerUp = r;
  best.valid = runnerUp.valid = false;
  best.status = LocalizeStatus::kNoMatch;
  bool tried = false;
  std::array<double, 2> searching{0, 0};  // the tilt the base search brings the points level for
  std::array<double, 2> foundAt{0, 0};    // that of the search which found `best`
  // Solves from `start` and keeps the result if it explains more landmarks (then a lower RMS)
  // than the best so far.
  const auto consider = [&](const Pose<double>& start) {
    LocalizeResult trial = r;
    solveFrom(start, &trial);
    // A trusted pose that leaves a visible landmark with a point just beyond the match gate
    // may be a near miss that fits most landmarks at the edge of the gate: solve again from it,
    // and keep whichever explains more.
    if (trial.valid && nearMisses(trial.pose) > 0) {
      LocalizeResult again = r;
      if (solveFrom(trial.pose, &again) && again.inliers > trial.inliers) trial = again;
    }
    const bool better =
        trial.valid && (!best.valid || trial.inliers > best.inliers ||
                        (trial.inliers == best.inliers && trial.rmsPx < best.rmsPx));
    if (better) {
      if (best.valid) runnerUp = best;
      best = trial;
      foundAt = searching;
    } else if (trial.valid && !runnerUp.valid) {
      runnerUp = trial;
    }
    if (!tried && !best.valid) best = trial;  // keep the first failure's reason
    tried = true;
  };
  // The base search on the points brought level for a tilt rx, ry; its hypotheses solved from
  // that tilt. Not `thorough` (a tilt of the sweep): only the hypotheses within the ambiguity
  // ratio of the best are solved, not the second pass's, which found nothing more there.
  const auto baseSearch = [&](double rx, double ry, bool thorough = true) {
    auto t0 = Clock::now();
    searching = {rx, ry};
    ++r.baseSearches;
    levelPoints(rx, ry);
    std::array<Hypothesis, kMaxWindows> windows, hyps;
    const int nWindows = selectWindows(windows);
    const double scanUs = microsSince(t0);
    r.scanUs += scanUs;
    r.searchUs += scanUs;
    std::int32_t triedSq = -1;  // the first pass's hypotheses score within this
    for (const double ratio : {config_.ambiguityRatio, kUnlimited}) {
      t0 = Clock::now();
      const int nHyps = searchWindows({windows.data(), std::size_t(nWindows)}, ratio, hyps);
      r.searchUs += microsSince(t0);
      for (int h = 0; h < nHyps; ++h) {
        if (hyps[h].scoreSq <= triedSq) continue;
        if (best.valid && hyps[h].scoreSq > scaledSq(hyps[0].scoreSq, config_.ambiguityRatio))
          break;
        t0 = Clock::now();
        const Hypothesis refined = refine(hyps[h]);
        r.refineUs += microsSince(t0);
        t0 = Clock::now();
        Pose<double> start;
        start.t << refined.x, refined.y, base_.grid.z;
        start.r << rx, ry, refined.rz;
        consider(start);
        r.solveUs += microsSince(t0);
      }
      // The unlimited pass can only add hypotheses scoring worse than ratio x the best, and a
      // full list already had `verify` of them within it: those again, all tried.
      if (!thorough || best.valid || nHyps == 0 ||
          nHyps == std::clamp(config_.verify, 1, kMaxWindows))
        break;
      triedSq = scaledSq(hyps[0].scoreSq, ratio);
    }
  };
  // The search by bearings alone: a sensor tilted or off the base's height moves every landmark's
  // image radially by tens of pixels but hardly turns it.
  const auto bearingSearch = [&] {
    auto t0 = Clock::now();
    searching = {0, 0};
    levelPoints(0, 0);
    std::array<BearingCandidate, kMaxBearingCandidates> cands;
    const int nCands = bearingCandidates(cands);
    r.searchUs += microsSince(t0);
    for (int c = 0; c < nCands; ++c) {
      t0 = Clock::now();
      Pose<double> start;
      if (solveFromBearings(cands[c], &start)) consider(start);
      r.solveUs += microsSince(t0);
    }
  };
  // The sweep's tilts from `first` on with norm up to `upTo` (radians), until one finds a trusted
  // pose; returns the index of the next one.
  const auto sweep = [&](std::size_t first, double upTo) {
    std::size_t k = first;
    for (; k < tilts_.size() && !best.valid && !overBudget() &&
           std::hypot(tilts_[k][0], tilts_[k][1]) <= upTo + 1e-12;
         ++k)
      baseSearch(tilts_[k][0], tilts_[k][1], false);
    return k;
  };
  if (prior != nullptr && !tilts_.empty() &&
      std::hypot(prior->r.x(), prior->r.y()) > degToRad(config_.tiltAgainDeg))
    baseSearch(prior->r.x(), prior->r.y());
  if (!best.valid) baseSearch(0, 0);
  // Nothing trusted: the sensor may be tilted. The base search again on the image brought level
  // for each tilt of the sweep, nearest to level first, until one finds a trusted pose: the
  // tilts up to innerTiltDeg, then the bearing search (which is cheap and selective where few
  // landmarks are in sight, and also finds a sensor off the base's height), then the rest.
  const std::size_t next = sweep(0, degToRad(config_.innerTiltDeg));
  if (!best.valid && config_.bearingSearch && !overBudget()) bearingSearch();
  if (!best.valid) sweep(next, kUnlimited);
  // A trusted pose that finds the sensor tilted: the base search, on an image that the tilt
  // moved, may have missed the right position and fitted a wrong one to the moved points (a
  // quarter of a degree moves landmarks near the horizon by 5 px). Its tilt is about right
  // either way (the wrong pose fits the same radial offsets): the search again with the points
  // brought level for it finds the right position, which explains more landmarks.
  if (best.valid && !tilts_.empty() &&
      std::hypot(best.pose.r.x() - foundAt[0], best.pose.r.y() - foundAt[1]) >
          degToRad(config_.tiltAgainDeg))
    baseSearch(best.pose.r.x(), best.pose.r.y());
  best.extractUs = r.extractUs;
  best.searchUs = r.searchUs;
  best.scanUs = r.scanUs;
  best.refineUs = r.refineUs;
  best.solveUs = r.solveUs;
  best.baseSearches = r.baseSearches;
  if (best.valid && runnerUp.valid && runnerUp.inliers + 1 >= best.inliers &&
      (runnerUp.pose.t - best.pose.t).head<2>().norm() > config_.ambiguityMm) {
    best.valid = false;
    best.status = LocalizeStatus::kAmbiguous;
  }
  return best;
}

}  // namespace syclop
