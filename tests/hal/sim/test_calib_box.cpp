// The calib-box map and its pattern file: the file describes the scene's checkerboard exactly,
// the pattern fills everything the mirror sees, and corners and the reference mark render where
// the exact projection puts them, for the nominal mounting and a slightly wrong one.
#include <gtest/gtest.h>

#include <toml++/toml.h>

#include <cmath>
#include <set>

#include "sim_fixtures.hpp"
#include "syclop/algo/extraction/xcorner.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop {
namespace {

struct Face {
  std::string name;
  Vec3<double> origin, column, row, normal;
};

struct Pattern {
  double square = 0;
  int columns = 0;
  int rows = 0;
  int blackParity = 0;
  std::vector<Face> faces;
  std::string referenceFace;
  int referenceColumn = 0;
  int referenceRow = 0;
  double referenceDiameter = 0;

  Vec3<double> corner(const Face& f, double c, double r) const {
    return f.origin + c * square * f.column + r * square * f.row;
  }
};

Vec3<double> vec(const toml::node_view<const toml::node>& n) {
  const toml::array* a = n.as_array();
  if (a == nullptr || a->size() != 3) return Vec3<double>::Constant(NAN);
  return {a->get(0)->value_or(NAN), a->get(1)->value_or(NAN), a->get(2)->value_or(NAN)};
}

const Pattern& pattern() {
  static const Pattern p = [] {
    Pattern p;
    const toml::table t = toml::parse_file(SYCLOP_SOURCE_DIR "/board/maps/calib-box/pattern.toml");
    p.square = t["pattern"]["square"].value_or(0.0);
    p.columns = t["pattern"]["columns"].value_or(0);
    p.rows = t["pattern"]["rows"].value_or(0);
    p.blackParity = t["pattern"]["black_parity"].value_or(-1);
    if (const toml::array* faces = t["face"].as_array())
      for (const toml::node& n : *faces) {
        const toml::table& f = *n.as_table();
        const toml::node_view<const toml::node> v{f};
        p.faces.push_back({v["name"].value_or(std::string()), vec(v["origin"]),
                           vec(v["column_direction"]), vec(v["row_direction"]), vec(v["normal"])});
      }
    p.referenceFace = t["reference"]["face"].value_or(std::string());
    p.referenceColumn = t["reference"]["column"].value_or(-1);
    p.referenceRow = t["reference"]["row"].value_or(-1);
    p.referenceDiameter = t["reference"]["diameter"].value_or(0.0);
    return p;
  }();
  return p;
}

const Face& referenceFace() {
  for (const Face& f : pattern().faces)
    if (f.name == pattern().referenceFace) return f;
  std::abort();
}

// Property: pattern.toml matches scene.obj: every corner it describes is a vertex of the mesh,
// and a ray from the axis to each square's centre meets black or white as the parity rule says,
// or the white reference mark in the square the file names.
TEST(CalibBox, PatternFileDescribesTheScene) {
  const Pattern& p = pattern();
  ASSERT_EQ(p.faces.size(), 4u);
  ASSERT_GT(p.square, 0);
  const Map& map = test::committedMap("calib-box");
  std::set<std::array<long, 3>> vertices;
  for (const Vec3<double>& v : map.scene.vertices)
    vertices.insert({std::lround(v.x() * 100), std::lround(v.y() * 100), std::lround(v.z() * 100)});
  const Bvh bvh(map.scene);
  int corners = 0;
  int squares = 0;
  for (const Face& f : p.faces) {
    for (int c = 0; c <= p.columns; ++c)
      for (int r = 0; r <= p.rows; ++r) {
        const Vec3<double> v = p.corner(f, c, r);
        EXPECT_TRUE(vertices.count(
            {std::lround(v.x() * 100), std::lround(v.y() * 100), std::lround(v.z() * 100)}))
            << f.name << " corner " << c << "," << r;
        ++corners;
      }
    for (int c = 0; c < p.columns; ++c)
      for (int r = 0; r < p.rows; ++r) {
        const Vec3<double> centre = p.corner(f, c + 0.5, r + 0.5);
        const Vec3<double> from(0, 0, centre.z());
        RayHit hit;
        ASSERT_TRUE(bvh.intersect(from.cast<float>(), (centre - from).cast<float>(), 0, 2, &hit));
        const std::string& got =
            map.scene.materials[map.scene.triangles[hit.triangle].material].name;
        const bool mark =
            f.name == p.referenceFace && c == p.referenceColumn && r == p.referenceRow;
        const char* want = mark                           ? "mark"
                           : (c + r) % 2 == p.blackParity ? "pattern_black"
                                                          : "pattern_white";
        EXPECT_EQ(got, want) << f.name << " square " << c << "," << r;
        ++squares;
      }
  }
  EXPECT_EQ(corners, 4 * (p.columns + 1) * (p.rows + 1));
  EXPECT_EQ(squares, 4 * p.columns * p.rows);
}

// Property: with the box mounted as designed (pose 0), every ray the mirror reflects meets an
// inner face inside the patterned band of rows, with at least 5 mm to spare.
TEST(CalibBox, PatternFillsWhatTheMirrorSees) {
  const Pattern& p = pattern();
  const Map& map = test::committedMap("calib-box");
  const Bvh bvh(map.scene);
  const SensorModel<double> m(test::paperSensorFile());
  const PoseTransform<double> pose(Pose<double>{});
  const double zLow = p.faces[0].origin.z();
  const double zHigh = zLow + p.rows * p.square;
  double seenLow = 1e9;
  double seenHigh = -1e9;
  int n = 0;
  for (int v = 0; v < m.params().height; v += 3)
    for (int u = 0; u < m.params().width; u += 3) {
      Ray<double> ray;
      if (!backProject(m, pose, Vec2<double>(u, v), &ray)) continue;
      RayHit hit;
      ASSERT_TRUE(
          bvh.intersect(ray.origin.cast<float>(), ray.dir.cast<float>(), 1e-3f, 1e9f, &hit));
      const Vec3<double> at = ray.origin + double(hit.t) * ray.dir;
      seenLow = std::min(seenLow, at.z());
      seenHigh = std::max(seenHigh, at.z());
      ++n;
    }
  std::printf("calib box: the mirror sees z = %.2f .. %.2f mm; pattern z = %.1f .. %.1f mm\n",
              seenLow, seenHigh, zLow, zHigh);
  EXPECT_GT(n, 20000);
  EXPECT_GE(seenLow, zLow + 5);
  EXPECT_LE(seenHigh, zHigh - 5);
}

// Property: for the box as designed and for one mounted 0.5 mm and 1.5 degrees off, the
// checkerboard's X-corners in clean renders lie within 0.1 px of their exact projections
// (corners 100..250 px from the centre, where a square is at least 7 px wide), and the
// reference mark renders white inside its black square.
TEST(CalibBox, CornersAndMarkRenderWhereProjected) {
  const Pattern& p = pattern();
  const Map& map = test::committedMap("calib-box");
  const Bvh bvh(map.scene);
  const SensorParams<double> sp = test::paperSensorFile();
  const Renderer renderer(sp, bvh);
  const Pose<double> poses[] = {
      Pose<double>{}, Pose<double>{Vec3<double>(0.5, -0.3, 0.4),
                                   Vec3<double>(degToRad(0.3), degToRad(-0.2), degToRad(1.5))}};
  for (const Pose<double>& pose : poses) {
    const PoseTransform<double> pt(pose);
    double worst = 0;
    int n = 0;
    int k = 0;
    for (const Face& f : p.faces)
      // Corners a square or more inside the pattern: the plain face around it is not
      // point-symmetric about the outermost ones.
      for (int c = 2; c < p.columns - 1; ++c)
        for (int r = 2; r < p.rows - 1; ++r) {
          if (++k % 6 != 0) continue;  // a sixth of them is plenty
          Vec2<double> px;
          if (projectExact(renderer.model(), pt, p.corner(f, c, r), &px) != Visibility::kSeen)
            continue;
          const double radius = std::hypot(px.x() - sp.u0, px.y() - sp.v0);
          if (radius < 100 || radius > 250) continue;
          RenderOptions o;
          const int i = int(std::lround(px.x()));
          const int j = int(std::lround(px.y()));
          o.window = {i - 14, j - 14, i + 14, j + 14};
          const Image img = renderer.render(pose, o);
          const auto x = refineXCorner(img.view(), px + Vec2<double>(0.5, 0.4));
          ASSERT_TRUE(x.has_value()) << f.name << " corner " << c << "," << r;
          const double e = (x->position - px).norm();
          EXPECT_LT(e, 0.1) << f.name << " corner " << c << "," << r;
          worst = std::max(worst, e), ++n;
        }
    std::printf("calib box pose %.1f,%.1f,%.1f: %d corners, worst %.4f px\n", pose.t.x(),
                pose.t.y(), pose.t.z(), n, worst);
    EXPECT_GT(n, 50);

    // The mark's centre is white; 4 mm from it along the row, still in the square, is black.
    const Face& rf = referenceFace();
    const double c = p.referenceColumn + 0.5;
    const double r = p.referenceRow + 0.5;
    Vec2<double> centre, beside;
    ASSERT_EQ(projectExact(renderer.model(), pt, p.corner(rf, c, r), &centre), Visibility::kSeen);
    ASSERT_EQ(projectExact(renderer.model(), pt, p.corner(rf, c + 0.4, r), &beside),
              Visibility::kSeen);
    RenderOptions o;
    o.window = {int(centre.x()) - 20, int(centre.y()) - 20, int(centre.x()) + 20,
                int(centre.y()) + 20};
    const GreyImage img = renderer.trace(pose, o);
    EXPECT_GT(img.at(int(std::lround(centre.x())), int(std::lround(centre.y()))), 200);
    EXPECT_LT(img.at(int(std::lround(beside.x())), int(std::lround(beside.y()))), 60);
  }
}

}  // namespace
}  // namespace syclop
