// The degraded frames of `syclop experiment robustness`.
#include "robustness_frames.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/formats/camera_file.hpp"

namespace syclop::cli {

namespace {

constexpr double kNominalHeightMm = 511.5;  // the base's height (`syclop base build`)
constexpr double kMaxStrayTiltDeg = 0.5;    // floor unevenness when tilt is not swept
// The ring of the image where landmarks are measurable (tests/data/frames/regenerate.sh).
constexpr double kMinRadiusPx = 80;
constexpr double kMaxRadiusPx = 245;
constexpr double kMinSeparationPx = 25;
constexpr double kFalseCornerClearancePx = 30;
constexpr int kMaxPoseDraws = 20000;

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A horizontal unit vector in a random direction (world frame).
Vec3<double> randomHeading(std::mt19937_64& rng) {
  const double a = uniform(rng, 0, 2 * std::numbers::pi);
  return {std::cos(a), std::sin(a), 0};
}

// A tilt of `deg` degrees about a random horizontal axis (rx, ry in radians).
void setTilt(double deg, Pose<double>& pose, std::mt19937_64& rng) {
  const Vec3<double> axis = randomHeading(rng);
  pose.r.x() = degToRad(deg) * axis.x();
  pose.r.y() = degToRad(deg) * axis.y();
}

// A built-in camera profile over `o`; the profiles are compiled in, so it cannot fail.
void setCamera(const char* profile, RenderOptions& o) {
  Result<RenderOptions> camera = loadCamera(profile, o);
  if (camera) o = *camera;
}

// The robot's speed, in a random direction on the floor, mm/s from m/s.
void setDrive(double metresPerSecond, RenderOptions& o, std::mt19937_64& rng) {
  o.motion.velocity = randomHeading(rng) * (metresPerSecond * 1000);
}

// The levels: what issue 12 asks the localizer to survive, and beyond it. A level equal to the
// undegraded frame (gain 1, rim 1, ...) is in each list as the reference.
const std::vector<Degradation> kDegradations = {
    {"exposure",
     "exposure gain (saturating at 255)",
     {0.3, 0.45, 0.7, 1.0, 1.5},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.options.gain = level; }},
    {"contrast",
     "targets' bright - dark difference (grey levels)",
     {25, 40, 60, 100, 209},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.contrastGrey = level; }},
    {"vignetting",
     "relative illumination at the mirror rim",
     {1.0, 0.7, 0.45, 0.3},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.options.vignettingRim = level; }},
    {"noise",
     "read noise sigma (grey levels)",
     {0, 1, 2.5, 5},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.options.noiseSigma = level; }},
    // The whole camera of the dim room against the same camera in normal light.
    {"dim",
     "camera: 0 pal-ccd (not interlaced), 1 pal-ccd-dim",
     {0, 1},
     [](double level, FrameDraw& d, std::mt19937_64&) {
       setCamera(level > 0 ? "pal-ccd-dim" : "pal-ccd", d.options);
       d.options.motion.interlaced = false;
     }},
    // Driving and turning at once over a 20 ms exposure: 90 deg/s per m/s, the issue's
    // 1 m/s + 90 deg/s at the top.
    {"blur",
     "speed (m/s), turning at 90 deg/s per m/s, 20 ms exposure",
     {0, 0.3, 0.6, 1.0},
     [](double level, FrameDraw& d, std::mt19937_64& rng) {
       d.options.motion.exposureMs = 20;
       setDrive(level, d.options, rng);
       const double turn = std::bernoulli_distribution(0.5)(rng) ? 1.0 : -1.0;
       d.options.motion.angularVelocity.z() = turn * degToRad(90 * level);
     }},
    {"interlaced",
     "speed (m/s), pal-ccd interlaced fields 20 ms apart",
     {0, 0.25, 0.5},
     [](double level, FrameDraw& d, std::mt19937_64& rng) {
       setCamera("pal-ccd", d.options);
       setDrive(level, d.options, rng);
     }},
    {"tilt",
     "tilt about a random horizontal axis (deg)",
     {0, 1, 2, 3, 5},
     [](double level, FrameDraw& d, std::mt19937_64& rng) { setTilt(level, d.truth, rng); }},
    {"height",
     "height from 511.5 mm (mm)",
     {-30, -15, 0, 15, 30},
     [](double level, FrameDraw& d, std::mt19937_64&) {
       d.truth.t.z() = kNominalHeightMm + level;
     }},
    {"occluded",
     "landmarks covered of 12",
     {0, 1, 2, 3, 4},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.hidden = int(level); }},
    {"false-corners",
     "false X-corners pasted",
     {0, 2, 5, 10},
     [](double level, FrameDraw& d, std::mt19937_64&) { d.falseCorners = int(level); }},
};

// The landmarks' images at `pose` when every one is usable (see drawFrame), else false.
bool usableImages(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                  const Pose<double>& pose, std::vector<Vec2<double>>* px) {
  const PoseTransform<double> tf(pose);
  const Vec2<double> centre(sensor.params().u0, sensor.params().v0);
  px->clear();
  for (const Landmark& l : landmarks) {
    Vec2<double> p;
    if (projectExact(sensor, tf, l.position, &p) != Visibility::kSeen) return false;
    const double r = (p - centre).norm();
    if (r < kMinRadiusPx || r > kMaxRadiusPx) return false;
    for (const Vec2<double>& q : *px)
      if ((p - q).norm() < kMinSeparationPx) return false;
    px->push_back(p);
  }
  return true;
}

// Places for the false corners in the landmarks' ring, clear of the landmarks and each other;
// fewer when the ring is too crowded.
std::vector<FalseCorner> placeFalseCorners(int count, const SensorModel<double>& sensor,
                                           const std::vector<Vec2<double>>& landmarkPx,
                                           std::mt19937_64& rng) {
  const Vec2<double> centre(sensor.params().u0, sensor.params().v0);
  std::vector<FalseCorner> out;
  for (int attempt = 0; attempt < 1000 && int(out.size()) < count; ++attempt) {
    const double r = uniform(rng, kMinRadiusPx, kMaxRadiusPx);
    const double a = uniform(rng, 0, 2 * std::numbers::pi);
    FalseCorner c;
    c.centre = centre + r * Vec2<double>(std::cos(a), std::sin(a));
    c.squarePx = uniform(rng, 6, 14);  // the real targets' squares: 6 px and more
    c.angleRad = uniform(rng, 0, std::numbers::pi / 2);
    const auto near = [&](const Vec2<double>& p) {
      return (p - c.centre).norm() < kFalseCornerClearancePx;
    };
    if (std::any_of(landmarkPx.begin(), landmarkPx.end(), near)) continue;
    if (std::any_of(out.begin(), out.end(), [&](const FalseCorner& o) { return near(o.centre); }))
      continue;
    out.push_back(c);
  }
  return out;
}

// The pixel box that covers landmark `l`'s 2x2 target: the bounding box of the images of its
// target's extent (+-square width along either horizontal axis, +-square height up), plus a
// pixel; the wall's direction is not in the map, so both horizontal axes are taken.
PixelWindow targetBox(const SensorModel<double>& sensor, const PoseTransform<double>& pose,
                      const Landmark& l, int width, int height) {
  const double w = l.squareWidthMm > 0 ? l.squareWidthMm : 100;
  const double h = l.squareHeightMm > 0 ? l.squareHeightMm : 100;
  double u0 = 1e9;
  double v0 = 1e9;
  double u1 = -1e9;
  double v1 = -1e9;
  for (const Vec3<double>& along : {Vec3<double>(w, 0, 0), Vec3<double>(0, w, 0)})
    for (double s : {-1.0, 1.0})
      for (double up : {-h, h}) {
        Vec2<double> p;
        const Vec3<double> corner = l.position + s * along + Vec3<double>(0, 0, up);
        if (projectExact(sensor, pose, corner, &p) != Visibility::kSeen) continue;
        u0 = std::min(u0, p.x());
        v0 = std::min(v0, p.y());
        u1 = std::max(u1, p.x());
        v1 = std::max(v1, p.y());
      }
  PixelWindow box;
  if (u1 < u0) return box;  // nothing of it seen
  box.i0 = std::max(0, int(std::floor(u0)) - 1);
  box.j0 = std::max(0, int(std::floor(v0)) - 1);
  box.i1 = std::min(width - 1, int(std::ceil(u1)) + 1);
  box.j1 = std::min(height - 1, int(std::ceil(v1)) + 1);
  return box;
}

// Fills `box` with its mean grey: a plain card held in front of the target.
void cover(GreyImage& img, const PixelWindow& box) {
  if (box.empty()) return;
  double sum = 0;
  for (int j = box.j0; j <= box.j1; ++j)
    for (int i = box.i0; i <= box.i1; ++i) sum += img.at(i, j);
  const double area = double(box.i1 - box.i0 + 1) * double(box.j1 - box.j0 + 1);
  const float mean = float(sum / area);
  for (int j = box.j0; j <= box.j1; ++j)
    for (int i = box.i0; i <= box.i1; ++i) img.pixels[size_t(j) * size_t(img.width) + i] = mean;
}

// Pastes a 2x2 checker of the targets' greys, each pixel the mean of 4 x 4 samples, so that its
// edges are as soft as the rendered ones.
void paste(GreyImage& img, const FalseCorner& c, float dark, float bright) {
  constexpr int kSamples = 4;
  const double reach = c.squarePx * std::numbers::sqrt2 + 1;
  const double cs = std::cos(c.angleRad);
  const double sn = std::sin(c.angleRad);
  const int i0 = std::max(0, int(std::floor(c.centre.x() - reach)));
  const int i1 = std::min(img.width - 1, int(std::ceil(c.centre.x() + reach)));
  const int j0 = std::max(0, int(std::floor(c.centre.y() - reach)));
  const int j1 = std::min(img.height - 1, int(std::ceil(c.centre.y() + reach)));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      float& px = img.pixels[size_t(j) * size_t(img.width) + i];
      double sum = 0;
      for (int b = 0; b < kSamples; ++b)
        for (int a = 0; a < kSamples; ++a) {
          const double du = i - 0.5 + (a + 0.5) / kSamples - c.centre.x();
          const double dv = j - 0.5 + (b + 0.5) / kSamples - c.centre.y();
          const double x = cs * du + sn * dv;
          const double y = -sn * du + cs * dv;
          if (std::abs(x) > c.squarePx || std::abs(y) > c.squarePx)
            sum += px;
          else
            sum += x * y > 0 ? bright : dark;
        }
      px = float(sum / (kSamples * kSamples));
    }
}

// The albedos of the targets' squares, or false when the map has no "black" and "white".
bool targetAlbedos(const Scene& scene, double* dark, double* bright) {
  const auto find = [&](const char* name, double* albedo) {
    for (const Material& m : scene.materials)
      if (m.name == name) {
        *albedo = m.albedo;
        return true;
      }
    return false;
  };
  return find("black", dark) && find("white", bright) && *bright > *dark;
}

}  // namespace

const std::vector<Degradation>& robustnessDegradations() {
  return kDegradations;
}

RenderOptions robustnessBaseOptions(int supersample) {
  RenderOptions o;
  o.supersample = supersample;
  o.blurSigma = 0.7;
  o.noiseSigma = 2;
  o.threads = 1;  // the frames are spread over the threads, not their rows
  return o;
}

Result<FrameSpec> drawFrame(std::uint64_t seed, int degradation, int level, int frame,
                            const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                            int supersample) {
  std::seed_seq seq{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(degradation),
                    std::uint32_t(level), std::uint32_t(frame)};
  std::mt19937_64 rng(seq);
  const Degradation& d = kDegradations[size_t(degradation)];
  FrameSpec spec;
  spec.degradation = degradation;
  spec.level = level;
  spec.frame = frame;
  std::vector<Vec2<double>> px;
  for (int attempt = 0;; ++attempt) {
    if (attempt == kMaxPoseDraws)
      return Error{std::string(d.name) + " " + std::to_string(d.levels[size_t(level)]) +
                   ": no pose found that sees every landmark"};
    FrameDraw draw;
    draw.options = robustnessBaseOptions(supersample);
    draw.truth.t << uniform(rng, 600, 2000), uniform(rng, 500, 1500), kNominalHeightMm;
    draw.truth.r.z() = degToRad(uniform(rng, 0, 360));
    setTilt(uniform(rng, 0, kMaxStrayTiltDeg), draw.truth, rng);
    d.apply(d.levels[size_t(level)], draw, rng);
    if (!usableImages(sensor, landmarks, draw.truth, &px)) continue;
    spec.draw = draw;
    break;
  }
  std::vector<int> order(landmarks.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
  std::shuffle(order.begin(), order.end(), rng);
  const int hidden = std::min(spec.draw.hidden, int(order.size()));
  spec.hidden.assign(order.begin(), order.begin() + hidden);
  spec.falseCorners = placeFalseCorners(spec.draw.falseCorners, sensor, px, rng);
  spec.draw.options.seed = rng();
  return spec;
}

Result<std::unique_ptr<RobustnessScenes>> RobustnessScenes::create(
    const SensorParams<double>& sensor, const Map& map, std::span<const FrameSpec> specs) {
  std::unique_ptr<RobustnessScenes> s(new RobustnessScenes(sensor, map.landmarks));
  double dark = 0;
  double bright = 1;
  const bool targets = targetAlbedos(map.scene, &dark, &bright);
  if (targets) {
    s->darkGrey_ = float(255 * dark);  // SPEC §4: a surface renders as 255 x its albedo
    s->brightGrey_ = float(255 * bright);
  }
  for (const FrameSpec& spec : specs) {
    const double contrast = spec.draw.contrastGrey;
    if (std::any_of(s->scenes_.begin(), s->scenes_.end(),
                    [&](const Entry& e) { return e.contrastGrey == contrast; }))
      continue;
    Scene scene = map.scene;
    if (contrast > 0) {
      if (!targets) return Error{"contrast: the map has no 'black' and 'white' target materials"};
      // Every albedo pulled toward the targets' mid-grey by the same factor, as a haze or a
      // flat light would: the targets then differ by `contrast` grey levels.
      const double mid = (dark + bright) / 2;
      const double k = std::min(1.0, contrast / (255 * (bright - dark)));
      for (Material& m : scene.materials) m.albedo = float(mid + (m.albedo - mid) * k);
    }
    Entry e;
    e.contrastGrey = contrast;
    e.bvh = std::make_unique<Bvh>(scene);
    e.renderer = std::make_unique<Renderer>(sensor, *e.bvh);
    s->scenes_.push_back(std::move(e));
  }
  return s;
}

const Renderer& RobustnessScenes::rendererFor(double contrastGrey) const {
  for (const Entry& e : scenes_)
    if (e.contrastGrey == contrastGrey) return *e.renderer;
  return *scenes_.front().renderer;  // create() made one for every spec
}

Image RobustnessScenes::render(const FrameSpec& spec) const {
  const Renderer& renderer = rendererFor(spec.draw.contrastGrey);
  GreyImage grey = renderer.expose(spec.draw.truth, spec.draw.options);
  const PoseTransform<double> tf(spec.draw.truth);
  for (int i : spec.hidden)
    cover(grey, targetBox(model_, tf, landmarks_[size_t(i)], grey.width, grey.height));
  for (const FalseCorner& c : spec.falseCorners) paste(grey, c, darkGrey_, brightGrey_);
  return renderer.finish(grey, spec.draw.options);
}

}  // namespace syclop::cli
