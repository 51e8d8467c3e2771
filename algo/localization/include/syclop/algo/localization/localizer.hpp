// The localization method end to end (SPEC §7): X-corner extraction, image-base scan with the
// partial Hausdorff distance, a fine search and the paper's refinement, then the robust LM solve
// with the exact model. No heap allocation per frame.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/extraction/landmark_extractor.hpp"
#include "syclop/algo/localization/share_runner.hpp"
#include "syclop/algo/matching/hausdorff.hpp"
#include "syclop/algo/matching/image_base.hpp"
#include "syclop/algo/solving/pose_solver.hpp"

namespace syclop {

// The solver's defaults, but a trusted pose needs 8 inliers: with 6 (exactly determined) or 7 a
// wrong match among clutter can fit as well as a right one.
inline PoseSolverOptions localizerSolverOptions() {
  PoseSolverOptions o;
  o.minInliers = 8;
  return o;
}

// Absolute thresholds for well-exposed frames (200 grey levels between a target's squares):
// the photometric terms off, so that the search examines only strong saddles.
inline ExtractorConfig brightExtractorConfig() {
  ExtractorConfig c;
  c.minStrength = 300;
  c.minContrast = 40;
  c.minRelativeStrength = 0;
  c.noiseStrength = 0;
  c.noiseContrast = 0;
  return c;
}

inline constexpr int kMaxWindows = 16;
inline constexpr int kMaxBearingCandidates = 16;

// The first solve from matches made by bearing alone: the image may be tens of pixels off
// radially (a tilted or raised sensor), so a wide Huber loss, and no verdict (solveFrom gives
// it after matching again from the result).
inline PoseSolverOptions bearingSolverOptions(const PoseSolverOptions& base) {
  PoseSolverOptions o = base;
  o.loss = RobustLoss::kHuber;
  o.lossScalePx = 20;
  o.refitInliers = false;
  o.inlierThresholdPx = 1e6;
  o.maxRmsPx = 1e6;
  return o;
}

// A grid of sensor poses about a centre: positions every stepMm within halfMm in x and y, each
// with orientations every yawStepDeg within yawHalfDeg.
struct SearchGrid {
  double halfMm, stepMm, yawHalfDeg, yawStepDeg;
};

struct LocalizerConfig {
  // Two extractions: the bright one first (absolute thresholds, the cheaper search of a
  // well-exposed frame), then, when it leaves no trusted pose, the photometric one (thresholds
  // relative to the frame's noise and each point's contrast: a dim, vignetted or clipped
  // frame). Once a frame needed the second, the next frames start with it until one does not.
  ExtractorConfig extractor = brightExtractorConfig();
  ExtractorConfig dimExtractor;
  bool dimFallback = true;
  PoseSolverOptions solver = localizerSolverOptions();
  int minPoints = 6;  // extracted points needed to try at all
  int modelRank = 8;  // K of the partial distance base -> image (landmarks), at least
  // and at least this share of the landmarks a position sees (8 of 12 in paper-lab, 10 of 16 in
  // a building where many are in sight: half of 16 let wrong positions score as well)
  double modelRankShare = 0.625;
  int imageRank = 8;  // K of image -> base (extracted points, clutter included)
  // The base scan keeps the best orientation of each position in each of this many sectors,
  // so that a wrong orientation scoring well cannot hide the right one of the same position.
  int orientationSectors = 8;
  int windows = 16;  // best base entries searched finely (<= kMaxWindows)
  int verify = 6;    // best fine-search hypotheses refined and solved, at most
  // About each window: the window plus a margin into its neighbours, and the orientations a
  // position up to a window away can make the base's best orientation miss; a step fine
  // enough that the best sample is within the refinement's first window (+-50 mm) of the
  // pose even when clutter lets a neighbouring sample score a little better.
  SearchGrid fine{300, 50, 15, 1};
  // Correspondences further apart than this are not used: a wide gate from the start pose
  // (refined, or the tracking prior), narrowing to a tight one over the solve's rounds.
  double startGatePx = 20;
  double matchGatePx = 3;
  // Hypotheses scoring beyond this factor of the best are not tried once a pose is trusted.
  double ambiguityRatio = 1.5;
  double ambiguityMm = 100;     // two trusted poses further apart than this are ambiguous
  double trackMaxStepMm = 150;  // tracking accepts a pose this close to the prior
  // The sensor may stand tilted (a ramp, an uneven floor, the robot rocking). A tilt of tau
  // moves a landmark's image radially by about tau dr/de, tens of pixels a degree near the
  // horizon where the cone spreads elevation: beyond the base's reach, though the solver
  // handles it once matched. So the base search can run on the extracted points brought back
  // to where a level sensor would see them (a first-order model of the tilt's offsets,
  // measured on the exact model at start-up), and its hypotheses are solved from that tilt.
  // When the level search trusts no pose: the tilts of a hexagonal grid tiltStepDeg apart
  // within maxTiltDeg, nearest to level first, until one trusts a pose (0: no sweep); those
  // beyond innerTiltDeg only after the bearing search below, which is cheaper where the
  // lattice is small. The base search tolerates about half a step of tilt (with 0.8 degrees,
  // the 6 tilts of the first ring find all 24 recorded office random frames). When the trusted
  // pose's own tilt is more than tiltAgainDeg from the one searched: the search again for it,
  // since a tilt too small to stop the search can still lead it to a wrong position that fits
  // the moved points (0.26 degrees did, 268 mm off, in the office floor's random-pose test).
  // A sensor keeps its tilt from one frame to the next (its mounting, the floor's slope): when
  // tracking fails, the first search is for the prior's tilt when that is more than
  // tiltAgainDeg, then the level one, then the sweep.
  double maxTiltDeg = 2.4;
  double tiltStepDeg = 0.8;
  double innerTiltDeg = 1.2;
  double tiltAgainDeg = 0.1;
  // A real-time loop must bound its step: once the frame's global search has taken this long,
  // the fallback searches (the sweep's tilts, the bearing search) start no new search, and the
  // frame is refused with the reason found so far. A frame no search can solve (a test pattern,
  // noise) otherwise pays for all of them: 136 ms here for a noise frame of paper-lab, ten
  // seconds on the emulated board. 0: no bound, so that results do not depend on the
  // machine's speed (the tests); syclopd takes half its cycle deadline.
  double searchBudgetMs = 0;
  // When the base search trusts no pose: a search by bearings alone over the lattice, for a
  // sensor tilted by up to ~5 degrees or off the base's height by tens of millimetres (whose
  // landmark images move radially, beyond the base's reach, but hardly turn). A landmark's
  // bearing matches a point's within the tolerance; the best `bearingVerify` positions at
  // least bearingApartMm apart are solved and judged like the base search's hypotheses.
  bool bearingSearch = true;
  double bearingToleranceDeg = 2.0;
  double bearingApartMm = 150;
  int bearingVerify = 8;  // <= kMaxBearingCandidates
};

enum class LocalizeStatus : std::uint8_t {
  kOk,
  kBadFrame,      // wrong size
  kTooFewPoints,  // extraction found fewer than minPoints, or too few matched
  kNoMatch,       // no base entry scores within bounds
  kAmbiguous,     // two distant poses explain the points equally well
  kDiverged,      // the solve did not converge or ran away
  kHighRms,       // converged but the residuals are too large
  kIllPosed,      // the matched landmarks do not fix the pose
};
const char* localizeStatusName(LocalizeStatus s);

struct LocalizeResult {
  bool valid = false;
  LocalizeStatus status = LocalizeStatus::kNoMatch;
  Pose<double> pose;  // mm, radians; cone frame in the world
  Mat<double, 6, 6> covariance = Mat<double, 6, 6>::Zero();
  double rmsPx = 0;
  int inliers = 0;
  int extracted = 0;
  bool tracked = false;  // solved from the prior without the global search
  bool dim = false;      // from the photometric extraction (LocalizerConfig::dimExtractor)
  // Microseconds per stage: extraction, base scan + fine search, refinement, LM solve.
  double extractUs = 0;
  double searchUs = 0;
  double refineUs = 0;
  double solveUs = 0;
  double scanUs = 0;     // of searchUs, the base scan alone
  int baseSearches = 0;  // base scans the global search ran (0 when tracked)
};

class Localizer {
 public:
  // All buffers are sized here; `base` must outlive the localizer. `landmarks` is the map's
  // list the base indexes (at most kMaxMapLandmarks).
  Localizer(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
            const ImageBaseView& base, const LocalizerConfig& config);

  // The memory the localizer takes for a base on `grid` (bytes): its lattice of views, one per
  // fine step over the grid's area and the fine search's reach, dominates.
  static double memoryBytes(const BaseGrid& grid, const LocalizerConfig& config);

  // Localizes one 8-bit frame. `prior` (tracking): a recent trusted pose to start from; when
  // that fails the global search runs.
  LocalizeResult locate(const ImageView& frame, const Pose<double>* prior = nullptr);

  // The same from points already extracted (pixels, image frame): for tests and for other
  // extractors.
  LocalizeResult locatePoints(std::span<const ImagePoint> points,
                              const Pose<double>* prior = nullptr);

  // The points extracted from the last frame.
  std::span<const ImagePoint> lastPoints() const { return {points_.data(), size_t(nPoints_)}; }

  // Runs the base scan's positions in runner->shares() shares at once (nullptr: on the caller's
  // thread). The results do not depend on it. Sizes the shares' buffers: call at start-up. The
  // runner must outlive the localizer or the next call.
  void useRunner(ShareRunner* runner);

 private:
  struct Hypothesis {
    double x = 0;
    double y = 0;
    double rz = 0;
    std::int32_t scoreSq = kNoMatchSq;
  };
  // The landmarks seen from one position at one orientation, about the apex image, in pixels
  // scaled by normal_ (so that turning the sensor about its axis nearly turns them rigidly).
  // Slot i is map landmark slots.id[i]: those the base finds visible near the position.
  struct ModelView {
    std::array<float, kEntryPoints> radius, angle;  // angle in radians
    float rz = 0;                                   // the orientation seen from, radians
    float turnSlack = 0;     // how far at most a rigid turn misplaces a landmark
    std::uint32_t seen = 0;  // bit i: slot i is seen
    BaseSlots16 slots;
  };
  // A position to search: views[view], seen from x, y.
  struct Candidate {
    int view;
    double x, y;
  };
  struct Polar {
    float radius, angle;
  };
  // A position of the lattice and the image turn (radians) at which `score` landmarks' bearings
  // meet extracted points.
  struct BearingCandidate {
    double x, y, turn;
    int score;
  };
  // The best score and its turn (radians) of lattice position `cell` (see bearingCandidates).
  int scoreBearings(int cell, int reach, double* turn);
  // The best positions by bearing, best first; returns how many.
  int bearingCandidates(std::span<BearingCandidate, kMaxBearingCandidates> out);
  // Matches by bearing at `cand` and solves; false when too few match or the solve runs away.
  bool solveFromBearings(const BearingCandidate& cand, Pose<double>* pose) const;
  LocalizeResult locateFromPoints(LocalizeResult r, const Pose<double>* prior);
  // Extraction with `extractor`, then locateFromPoints.
  LocalizeResult locateWith(LandmarkExtractor* extractor, const ImageView& frame,
                            const Pose<double>* prior);
  // Landmark l seen from (x, y) at the base height, orientation (cos, sin) of rz, no tilt
  // (virtual model).
  bool project(double x, double y, double cosRz, double sinRz, const Landmark& l,
               Vec2<double>* px) const;
  const Landmark& landmarkOf(const ModelView& view, int slot) const {
    return landmarks_[view.slots.id[std::size_t(slot)]];
  }
  // The landmarks visible from the base's cell nearest to (x, y), seen from there at rz.
  ModelView viewFrom(double x, double y, double rz) const;
  // The lattice's view nearest to (x, y): its slots are the landmarks to expect there.
  const ModelView& viewNear(double x, double y) const {
    return lattice_[std::size_t(latticeIndex(x, y))];
  }
  // The largest misplacement of a landmark when `view` is turned rigidly instead of projected.
  float measureTurnSlack(const ModelView& view, double x, double y) const;
  // Turns k < count (<= kMaxTurns) of a view: the sensor turned by firstRad + k stepRad about
  // its axis from the view's orientation. The turns at which h_K(model -> image) can be within
  // boundSq: bit k % 64 of out[k / 64]. `circular`: the turns make the whole circle (the last
  // is next to the first). Returns whether any is.
  static constexpr int kMaxTurnWords = 12;
  static constexpr int kMaxTurns = 64 * kMaxTurnWords;
  bool turnsWithin(const ModelView& view, double firstRad, double stepRad, int count,
                   std::int32_t boundSq, bool circular, std::uint64_t* out) const;
  template <int kWords>
  bool turnsWithinWords(const ModelView& view, double firstRad, double stepRad, int count,
                        std::int32_t boundSq, bool circular, std::uint64_t* out) const;
  // The same for at most 64 turns, not circular.
  std::uint64_t turnsWithin(const ModelView& view, double firstRad, double stepRad, int count,
                            std::int32_t boundSq) const;
  // Writes entries for the turns in `turns` (bit b: turn firstTurn + b of the base's
  // orientations) of a base view turned rigidly about the apex image, in order; returns how
  // many. The base scan's approximation: within the view's turnSlack of a projection.
  int writeRigidTurns(const ModelView& view, int firstTurn, std::uint64_t turns,
                      BaseEntry16* out) const;
  // Writes the base entries (exact projections) of the turns in `turns` of a candidate, in
  // order; returns how many.
  int writeTurns(const Candidate& cand, const ModelView& view, double firstRad, double stepRad,
                 std::uint64_t turns, BaseEntry16* out) const;
  // The best pose within boundSq among candidates[0, n), each at the orientations of `grid`
  // about rz (kNoMatchSq when there is none).
  Hypothesis bestOf(const Candidate* candidates, int n, const ModelView* views, double rz,
                    const SearchGrid& grid, std::int32_t boundSq, BaseEntry16* entries) const;
  // K of the partial distance from a view to the image: modelRank, or more where the view
  // has many landmarks (modelRankShare of them), so that a view of 16 is not matched by half.
  int modelRankOf(const ModelView& view) const {
    if (config_.modelRank == kRankAll) return std::popcount(view.seen);
    const int share = int(std::ceil(config_.modelRankShare * std::popcount(view.seen) - 1e-9));
    return std::max(config_.modelRank, share);
  }
  // A bound from below on h_K(view -> image) at any turn (squared, fixed point), from the
  // landmarks' distances to the apex image alone.
  std::int32_t radialBoundSq(const ModelView& view, int k) const;
  // The base entries that start the fine search, best first; returns how many.
  int selectWindows(std::span<Hypothesis, kMaxWindows> windows);
  // A window of the base scan and where it was found: positionOrder_ index x 64 + sector (the
  // order a single pass takes them in, which breaks ties between equal scores).
  struct Window : Hypothesis {
    std::int32_t order = 0;
  };
  // One share's part of the base scan: the positions share, share + shares, ... of
  // positionOrder_ into its own list of windows, within its own bound and sharedBoundSq_.
  struct ScanShare {
    std::vector<BaseEntry16> entries;
    std::vector<Candidate> candidates;
    std::array<Window, kMaxWindows> windows;
    int n = 0;
  };
  void scanShare(int share, int shares);
  // `candidates` and `entries`: the buffers of the share that searches.
  Hypothesis fineSearch(const Hypothesis& window, std::int32_t boundSq, Candidate* candidates,
                        BaseEntry16* entries) const;
  // One share's fine searches (see searchWindows): windows share, share + shares, ...
  void fineShare(int share);
  int latticeIndex(double x, double y) const;  // of the lattice position nearest to x, y
  // The fine search of every window: the `verify` best distinct hypotheses that score within
  // ratio of the best of them, best first; returns how many.
  int searchWindows(std::span<const Hypothesis> windows, double ratio,
                    std::span<Hypothesis, kMaxWindows> hyps);
  // The paper's refinement: every pose of each stage's grid about the best so far.
  Hypothesis refine(const Hypothesis& start);
  // Matches at `pose`, solves; fills result. Returns true when the solution is valid.
  bool solveFrom(const Pose<double>& pose, LocalizeResult* result) const;
  // Landmarks seen from `pose` whose nearest point lies between the match gate and three times
  // it: what a pose a little off leaves.
  int nearMisses(const Pose<double>& pose) const;

  // Start-up: tiltGain_ from the exact model.
  void measureTiltGain();
  // Fills polar_ and searchImage_ from points_, as a level sensor would see them when the
  // sensor is tilted by rx, ry (radians, sensor frame; 0, 0: the points as extracted).
  void levelPoints(double rx, double ry);

  SensorModel<double> sensor_;
  std::vector<Landmark> landmarks_;
  ImageBaseView base_;
  // Start-up: the base's positions as views (from its images at rz = 0), for the global scan;
  // the image turn of each of its orientations (cos, sin of imageTurn_ k step).
  std::vector<ModelView> baseViews_;
  std::vector<std::array<float, 2>> baseTurns_;
  // Per frame: the base's positions by radialBoundSq, as the scan takes them.
  std::vector<std::pair<std::int32_t, std::int32_t>> positionOrder_;
  LocalizerConfig config_;
  LandmarkExtractor extractor_;
  LandmarkExtractor dimExtractor_;
  bool dimFirst_ = false;  // the last trusted pose came from the photometric extraction
  PoseSolver solver_;
  PoseSolver bearingSolver_;
  const HausdorffKernel* kernel_;
  Vec2<double> apexPx_;
  double imageTurn_ = 1;  // image rotation per unit rz about the apex image (+1 or -1)
  // Pixel offsets times this are in units of the same size along u and v, s / au and s / av
  // with s = sqrt(au av); normalMax_, the larger, bounds how they stretch a distance.
  Vec2<double> normal_ = Vec2<double>::Ones();
  double normalMax_ = 1;
  float maxTurnSlack_ = 0;  // over the lattice
  // Start-up: the views from a lattice of positions fine.stepMm apart over the base's area and
  // the fine search's margin, at orientation 0 (the fine search turns them).
  std::vector<ModelView> lattice_;
  int latticeNx_ = 0;
  int latticeNy_ = 0;
  double latticeX0_ = 0;
  double latticeY0_ = 0;
  // Per frame: the extracted points about the apex image (in the views' units), by increasing
  // radius; scratch.
  std::array<Polar, kMaxSetPoints> polar_{};
  // Per frame: for each whole radius r, the first of polar_ at radius r or more (the filter's
  // bands start there instead of a binary search); radii beyond the last bin share it.
  static constexpr int kRadiusBins = 1024;
  std::array<std::uint8_t, kRadiusBins + 1> radiusStart_{};
  // The first of polar_[0, nPoints_) with radius >= r.
  const Polar* firstFrom(float r) const;
  // The bearing search's votes: per one-degree turn, the landmarks voting for it (bit i), and
  // the turns written for the current position.
  std::array<std::uint16_t, 360> bearingMask_{};
  std::array<std::uint64_t, 360> bearingPoints_{};  // the points voting (bit j)
  std::array<std::uint16_t, kEntryPoints * kMaxSetPoints> bearingTouched_{};
  std::vector<Candidate> candidates_;
  std::vector<ModelView> views_;  // the refinement's positions
  std::vector<BaseEntry16> entries_;
  ShareRunner* runner_ = nullptr;
  std::vector<ScanShare> scanShares_;  // one per share of the runner (one without)
  std::vector<Window> merged_;         // their windows together
  // The scores of the windows every share has found, the best `windows` of them: once there
  // are that many, no window above the worst can make the merged list (sharedBoundSq_;
  // kMaxDistSq before).
  std::mutex boundMutex_;
  std::array<std::int32_t, kMaxWindows> boundScores_{};
  int boundCount_ = 0;
  std::atomic<std::int32_t> sharedBoundSq_{kMaxDistSq};
  // The fine searches' shares: the windows, the ratio, and per window its result once done.
  std::span<const Hypothesis> fineWindows_;
  double fineRatio_ = 1;
  std::array<Hypothesis, kMaxWindows> fineFound_{};
  std::array<std::atomic<bool>, kMaxWindows> fineDone_{};
  std::array<ImagePoint, kMaxSetPoints> points_{};
  int nPoints_ = 0;
  ImagePoints image_;        // points_ as extracted: what the solves match
  ImagePoints searchImage_;  // the same brought level for the tilt searched: what scans score
  // Start-up: how a tilt moves a point at image radius r (per unit of the views, up to the
  // image's corner): dr and d(angle) per radian of rx and of ry, each as the coefficients of
  // the cosine and sine of the point's angle about the apex image.
  struct TiltGain {
    std::array<float, 4> radial{}, angular{};  // rx: [0] cos, [1] sin; ry: [2] cos, [3] sin
  };
  std::vector<TiltGain> tiltGain_;
  std::vector<std::array<double, 2>> tilts_;  // the sweep (radians), nearest to level first
};

}  // namespace syclop
