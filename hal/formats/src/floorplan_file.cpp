// floorplan.txt: the line-by-line check of walls and landmarks, then the scene and the landmark
// list built from them.
#include "syclop/formats/floorplan_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <span>

#include "syclop/formats/map_file.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop {

namespace {

struct Wall {
  Vec2<double> a, b;  // the measured face, room on the left from a to b
  double height = 0;
  double thickness = 0;
  int line = 0;
};

struct PlanLandmark {
  Landmark landmark;  // position as measured
  int line = 0;
};

struct FloorPlan {
  std::vector<Wall> walls;
  std::vector<PlanLandmark> landmarks;
};

// One vertical face of a wall: points origin + u * along + z * up for u in 0..width, z in
// 0..height; `normal` points out of the wall.
struct Face {
  Vec2<double> origin, along, normal;
  double width = 0;
  double height = 0;
  int wallLine = 0;
  int side = 0;  // 0: the measured face, 1: the back face
};

// A value's range: lo < v (lo <= v when closedLow) and v <= hi.
struct Range {
  double lo, hi;
  bool closedLow;
};
constexpr Range kCoordinate{-kFloorPlanMaxCoordinateMm, kFloorPlanMaxCoordinateMm, true};
constexpr Range kHeight{0, kFloorPlanMaxCoordinateMm, false};
constexpr Range kThickness{0, kFloorPlanMaxThicknessMm, false};
constexpr Range kSquare{kMinSquareMm, kMaxSquareMm, true};

std::optional<std::string> outOf(double v, const Range& r) {
  if ((r.closedLow ? v >= r.lo : v > r.lo) && v <= r.hi) return std::nullopt;
  return std::string("must be ") + (r.closedLow ? "" : "> ") + formatNumber(r.lo) +
         (r.closedLow ? ".." : " and at most ") + formatNumber(r.hi) + " mm";
}

// Reads words[first..] as the named fields, each checked against its range before use.
std::optional<Error> readNumbers(const std::vector<std::string_view>& words, size_t first,
                                 std::span<const char* const> names, std::span<const Range> ranges,
                                 const std::string& where, const std::string& what, double* out) {
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string word(words[first + k]);
    const std::optional<double> v = parseFinite(word);
    if (!v) return Error{where + what + " " + names[k] + " '" + word + "' is not a finite number"};
    if (const auto bad = outOf(*v, ranges[k]))
      return Error{where + what + " " + names[k] + " '" + word + "' " + *bad};
    out[k] = *v;
  }
  return std::nullopt;
}

Result<Wall> parseWall(const std::vector<std::string_view>& w, const std::string& where) {
  if (w.size() != 6 && w.size() != 7)
    return Error{where + "expected 'wall X1 Y1 X2 Y2 HEIGHT [THICKNESS]', got '" + joinWords(w) +
                 "'"};
  static constexpr const char* kNames[] = {"X1", "Y1", "X2", "Y2", "HEIGHT", "THICKNESS"};
  static constexpr Range kRanges[] = {kCoordinate, kCoordinate, kCoordinate,
                                      kCoordinate, kHeight,     kThickness};
  double v[6] = {0, 0, 0, 0, 0, kFloorPlanDefaultThicknessMm};
  const size_t n = w.size() - 1;
  if (auto e = readNumbers(w, 1, std::span(kNames, n), std::span(kRanges, n), where, "wall", v))
    return *e;
  Wall wall{Vec2<double>(v[0], v[1]), Vec2<double>(v[2], v[3]), v[4], v[5], 0};
  if ((wall.b - wall.a).norm() < kFloorPlanMinWallLengthMm)
    return Error{where + "wall from (" + formatNumber(v[0]) + ", " + formatNumber(v[1]) + ") to (" +
                 formatNumber(v[2]) + ", " + formatNumber(v[3]) +
                 ") has zero length (its ends must be at least " +
                 formatNumber(kFloorPlanMinWallLengthMm) + " mm apart)"};
  return wall;
}

Result<Landmark> parseLandmark(const std::vector<std::string_view>& w, const std::string& where) {
  if (w.size() != 5 && w.size() != 7)
    return Error{where + "expected 'landmark ID X Y Z [SQUARE_W SQUARE_H]', got '" + joinWords(w) +
                 "'"};
  const std::optional<long> id = parseInteger(w[1]);
  if (!id || *id < 0 || *id > kMaxLandmarkId)
    return Error{where + "landmark id '" + std::string(w[1]) + "' must be an integer 0.." +
                 std::to_string(kMaxLandmarkId)};
  const std::string what = "landmark " + std::to_string(*id);
  static constexpr const char* kNames[] = {"X", "Y", "Z"};
  static constexpr Range kRanges[] = {kCoordinate, kCoordinate, kCoordinate};
  double xyz[3];
  if (auto e = readNumbers(w, 2, kNames, kRanges, where, what, xyz)) return *e;
  Landmark l{int(*id), Vec3<double>(xyz[0], xyz[1], xyz[2]), kFloorPlanDefaultSquareWidthMm,
             kFloorPlanDefaultSquareHeightMm};
  if (w.size() == 7) {
    static constexpr const char* kSizeNames[] = {"SQUARE_W", "SQUARE_H"};
    static constexpr Range kSizeRanges[] = {kSquare, kSquare};
    double size[2];
    if (auto e = readNumbers(w, 5, kSizeNames, kSizeRanges, where, what, size)) return *e;
    l.squareWidthMm = size[0];
    l.squareHeightMm = size[1];
  }
  return l;
}

Result<FloorPlan> parsePlanLines(const std::string& text, const std::string& name) {
  FloorPlan plan;
  std::map<int, int> idLine;
  const std::optional<Error> e =
      forEachWordLine(text, [&](int line, const auto& w) -> std::optional<Error> {
        const std::string where = name + ":" + std::to_string(line) + ": ";
        if (w[0] == "wall") {
          auto wall = parseWall(w, where);
          if (!wall) return wall.error();
          wall->line = line;
          plan.walls.push_back(*wall);
        } else if (w[0] == "landmark") {
          auto l = parseLandmark(w, where);
          if (!l) return l.error();
          if (const auto it = idLine.find(l->id); it != idLine.end())
            return Error{where + "duplicate landmark id " + std::to_string(l->id) +
                         " (first on line " + std::to_string(it->second) + ")"};
          if (plan.landmarks.size() == kMaxMapLandmarks)
            return Error{where + "landmark " + std::to_string(l->id) + ": a map holds at most " +
                         std::to_string(kMaxMapLandmarks) + " landmarks"};
          idLine[l->id] = line;
          plan.landmarks.push_back({*l, line});
        } else {
          return Error{where + "unknown keyword '" + std::string(w[0]) +
                       "' (expected 'wall' or 'landmark')"};
        }
        return std::nullopt;
      });
  if (e) return *e;
  if (plan.walls.empty()) return Error{name + ": no walls"};
  if (plan.landmarks.empty()) return Error{name + ": no landmarks"};
  return plan;
}

// The wall's two long faces: the measured one (normal to the left of a -> b) and the back one.
std::array<Face, 2> facesOf(const Wall& w) {
  const double length = (w.b - w.a).norm();
  const Vec2<double> d = (w.b - w.a) / length;
  const Vec2<double> left(-d.y(), d.x());
  const Face front{w.a, d, left, length, w.height, w.line, 0};
  const Face back{w.b - w.thickness * left, -d, -left, length, w.height, w.line, 1};
  return {front, back};
}

// A target on a face: where its centre is along the face and up it.
struct Placement {
  Face face;
  double u = 0;
  double z = 0;
};

// The face a landmark was measured on (the nearest within the tolerance, with the landmark
// inside its outline), its target checked to fit on it.
Result<Placement> place(const PlanLandmark& pl, const std::vector<Wall>& walls,
                        const std::string& name) {
  const Landmark& l = pl.landmark;
  const std::string where =
      name + ":" + std::to_string(pl.line) + ": landmark " + std::to_string(l.id) + " ";
  const Vec2<double> p = l.position.head<2>();
  std::optional<Placement> best;
  double bestOff = std::numeric_limits<double>::infinity();
  for (const Wall& w : walls)
    for (const Face& f : facesOf(w)) {
      const double off = std::abs((p - f.origin).dot(f.normal));
      const double u = (p - f.origin).dot(f.along);
      if (off > kFloorPlanOnWallToleranceMm || off >= bestOff) continue;
      if (u < 0 || u > f.width || l.position.z() < 0 || l.position.z() > f.height) continue;
      best = Placement{f, u, l.position.z()};
      bestOff = off;
    }
  if (!best)
    return Error{where + "(" + formatNumber(l.position.x()) + ", " + formatNumber(l.position.y()) +
                 ", " + formatNumber(l.position.z()) + ") is not on any wall face (within " +
                 formatNumber(kFloorPlanOnWallToleranceMm) + " mm)"};
  const double w = l.squareWidthMm;
  const double h = l.squareHeightMm;
  if (best->u < w || best->u > best->face.width - w || best->z < h ||
      best->z > best->face.height - h)
    return Error{where + "target (" + formatNumber(2 * w) + " x " + formatNumber(2 * h) +
                 " mm) does not fit on the face of the wall on line " +
                 std::to_string(best->face.wallLine)};
  return *best;
}

Vec3<double> onFace(const Face& f, double u, double z, double front) {
  const Vec2<double> p = f.origin + u * f.along + front * f.normal;
  return Vec3<double>(p.x(), p.y(), z);
}

class SceneBuilder {
 public:
  std::uint32_t material(const char* name, float albedo) {
    scene_.materials.push_back({name, albedo});
    return std::uint32_t(scene_.materials.size() - 1);
  }
  // A planar convex quad, corners in order around it.
  void quad(std::uint32_t m, const Vec3<double>& a, const Vec3<double>& b, const Vec3<double>& c,
            const Vec3<double>& d) {
    const auto first = std::uint32_t(scene_.vertices.size());
    for (const Vec3<double>& v : {a, b, c, d}) scene_.vertices.push_back(v);
    scene_.triangles.push_back({{first, first + 1, first + 2}, m});
    scene_.triangles.push_back({{first, first + 2, first + 3}, m});
  }
  // The four sides and the top of a prism over a quadrilateral footprint, from z0 to z1 (the
  // bottom stands on the floor).
  void prism(std::uint32_t m, const std::array<Vec2<double>, 4>& footprint, double z0, double z1) {
    const auto at = [&](size_t k, double z) {
      return Vec3<double>(footprint[k % 4].x(), footprint[k % 4].y(), z);
    };
    for (size_t k = 0; k < 4; ++k) quad(m, at(k, z0), at(k + 1, z0), at(k + 1, z1), at(k, z1));
    quad(m, at(0, z1), at(1, z1), at(2, z1), at(3, z1));
  }
  Scene take() { return std::move(scene_); }

 private:
  Scene scene_;
};

// Black top left and bottom right, seen from in front. Seen so, `along` runs to the left on
// every face (the front face's along is a -> b with the room on the left of it).
void addTarget(SceneBuilder& s, std::uint32_t black, std::uint32_t white, const Placement& p,
               double w, double h) {
  const double f = kFloorPlanTargetFrontMm;
  for (const int left : {-1, 1})
    for (const int up : {-1, 1}) {
      const double u1 = p.u + left * w;
      const double z1 = p.z + up * h;
      s.quad(left * up > 0 ? black : white, onFace(p.face, p.u, p.z, f), onFace(p.face, u1, p.z, f),
             onFace(p.face, u1, z1, f), onFace(p.face, p.u, z1, f));
    }
}

// Every landmark's face and place on it, in file order; two targets on one face must not overlap.
Result<std::vector<Placement>> placeLandmarks(const FloorPlan& plan, const std::string& name) {
  std::vector<Placement> placements;
  for (size_t i = 0; i < plan.landmarks.size(); ++i) {
    auto p = place(plan.landmarks[i], plan.walls, name);
    if (!p) return p.error();
    const Landmark& l = plan.landmarks[i].landmark;
    for (size_t j = 0; j < i; ++j) {
      const Landmark& o = plan.landmarks[j].landmark;
      const Placement& q = placements[j];
      if (q.face.wallLine == p->face.wallLine && q.face.side == p->face.side &&
          std::abs(q.u - p->u) < l.squareWidthMm + o.squareWidthMm &&
          std::abs(q.z - p->z) < l.squareHeightMm + o.squareHeightMm)
        return Error{name + ":" + std::to_string(plan.landmarks[i].line) + ": landmark " +
                     std::to_string(l.id) + " target overlaps that of landmark " +
                     std::to_string(o.id) + " (line " + std::to_string(plan.landmarks[j].line) +
                     ")"};
    }
    placements.push_back(*p);
  }
  return placements;
}

// The wall boxes, the targets, and the floor and enclosure around them.
Scene buildScene(const FloorPlan& plan, const std::vector<Placement>& placements) {
  SceneBuilder s;
  const std::uint32_t floor = s.material("floor", kFloorPlanFloorAlbedo);
  const std::uint32_t wall = s.material("wall", kFloorPlanWallAlbedo);
  const std::uint32_t black = s.material("target_black", kFloorPlanBlackAlbedo);
  const std::uint32_t white = s.material("target_white", kFloorPlanWhiteAlbedo);
  const std::uint32_t enclosure = s.material("enclosure", kFloorPlanEnclosureAlbedo);

  Vec2<double> lo = Vec2<double>::Constant(std::numeric_limits<double>::infinity());
  Vec2<double> hi = -lo;
  double top = 0;
  for (const Wall& w : plan.walls) {
    const auto [front, back] = facesOf(w);
    const std::array<Vec2<double>, 4> footprint = {
        front.origin, back.origin + back.width * back.along, back.origin,
        front.origin + front.width * front.along};
    s.prism(wall, footprint, 0, w.height);
    for (const Vec2<double>& c : footprint) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    top = std::max(top, w.height);
  }
  for (size_t i = 0; i < placements.size(); ++i) {
    const Landmark& l = plan.landmarks[i].landmark;
    addTarget(s, black, white, placements[i], l.squareWidthMm, l.squareHeightMm);
  }

  const double margin = kFloorPlanEnclosureMarginMm;
  lo -= Vec2<double>::Constant(margin);
  hi += Vec2<double>::Constant(margin);
  const std::array<Vec2<double>, 4> outline = {lo, Vec2<double>(hi.x(), lo.y()), hi,
                                               Vec2<double>(lo.x(), hi.y())};
  s.quad(floor, Vec3<double>(lo.x(), lo.y(), 0), Vec3<double>(hi.x(), lo.y(), 0),
         Vec3<double>(hi.x(), hi.y(), 0), Vec3<double>(lo.x(), hi.y(), 0));
  s.prism(enclosure, outline, 0, top + margin);
  return s.take();
}

}  // namespace

Result<Map> parseFloorPlan(const std::string& text, const std::string& name) {
  auto plan = parsePlanLines(text, name);
  if (!plan) return plan.error();
  auto placements = placeLandmarks(*plan, name);
  if (!placements) return placements.error();
  Map map{buildScene(*plan, *placements), {}};
  for (size_t i = 0; i < placements->size(); ++i) {
    const Placement& p = (*placements)[i];
    Landmark l = plan->landmarks[i].landmark;
    l.position = onFace(p.face, p.u, p.z, kFloorPlanTargetFrontMm);
    map.landmarks.push_back(l);
  }
  return map;
}

Result<Map> loadFloorPlan(const std::string& path) {
  auto text = readTextFile(path, "floor plan");
  if (!text) return text.error();
  return parseFloorPlan(*text, path);
}

}  // namespace syclop
