// Floor-plan maps (floorplan.txt): a small room becomes the scene and landmarks the format
// promises, a broken plan is refused with one line naming the file and line, a map folder is one
// kind or the other, and a landmark's target renders at the exact projection of its point.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "sim_fixtures.hpp"
#include "syclop/algo/extraction/xcorner.hpp"
#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/floorplan_file.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

// A 3 x 2 m room, walls listed counter-clockwise (room on the left), a 0.8 m door gap in the
// south wall; eight lines, so that an appended line is line 9.
const std::string kRoom = R"(# a small room
wall 0 0 1000 0 2000
wall 1800 0 3000 0 2000      # after the door gap
wall 3000 0 3000 2000 2000
wall 3000 2000 0 2000 2000 150
wall 0 2000 0 0 2000
landmark 1 3000 1000 520     # east wall
landmark 2 1500 2010 560     # north wall, measured 10 mm behind its face
)";

// The 4097th landmark of a plan is refused on its line, before any target is placed.
TEST(FloorPlan, HoldsAtMost4096Landmarks) {
  std::string plan = "wall 0 0 1000 0 2000\n";
  for (std::size_t i = 1; i <= kMaxMapLandmarks + 1; ++i)
    plan += "landmark " + std::to_string(i) + " 500 0 500\n";
  const auto m = parseFloorPlan(plan, "p.txt");
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().message, "p.txt:4098: landmark 4097: a map holds at most 4096 landmarks");
}

// Property: the room's scene is the floor, five walls as boxes (4 sides + top), the three
// targets as 4 quads each, and the enclosure (4 sides + ceiling), all as triangles; it lies in
// the walls' extent grown by 1 m (and 1 m above the highest wall); each landmark is its target
// centre 1 mm in front of its face, with the default or the given square size.
TEST(FloorPlan, SmallRoomScene) {
  const auto m = parseFloorPlan(kRoom + "landmark 3 500 0 500 150 70\n", "plan.txt");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->scene.triangles.size(), 2u + 5u * 10u + 3u * 8u + 10u);
  Vec3<double> lo = m->scene.vertices[0];
  Vec3<double> hi = lo;
  for (const Vec3<double>& v : m->scene.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_EQ(lo, Vec3<double>(-1100, -1100, 0));
  EXPECT_EQ(hi, Vec3<double>(4100, 3150, 3000));  // the north wall is 150 mm thick
  std::vector<std::string> names;
  for (const Material& mat : m->scene.materials) names.push_back(mat.name);
  EXPECT_EQ(names, (std::vector<std::string>{"floor", "wall", "target_black", "target_white",
                                             "enclosure"}));
  ASSERT_EQ(m->landmarks.size(), 3u);
  EXPECT_EQ(m->landmarks[0].id, 1);
  EXPECT_EQ(m->landmarks[0].position, Vec3<double>(2999, 1000, 520));
  EXPECT_EQ(m->landmarks[0].squareWidthMm, 130);
  EXPECT_EQ(m->landmarks[0].squareHeightMm, 60);
  EXPECT_EQ(m->landmarks[1].position, Vec3<double>(1500, 1999, 560));
  EXPECT_EQ(m->landmarks[2].position, Vec3<double>(500, 1, 500));
  EXPECT_EQ(m->landmarks[2].squareWidthMm, 150);
  EXPECT_EQ(m->landmarks[2].squareHeightMm, 70);
}

// Property: the enclosure closes the scene: from points inside the room, in its door and far
// outside the walls (but inside the enclosure), rays in 2000 directions spread over the whole
// sphere all hit a triangle, so no sample of a render is black for want of a surface.
TEST(FloorPlan, NoRayLeavesTheScene) {
  const auto m = parseFloorPlan(kRoom, "plan.txt");
  ASSERT_TRUE(m) << m.error().message;
  const Bvh bvh(m->scene);
  constexpr int kDirections = 2000;
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));  // Fibonacci sphere
  for (const Vec3<float>& o : {Vec3<float>(1500, 1000, 511.5f), Vec3<float>(1400, 0, 800),
                               Vec3<float>(-900, 3000, 2900), Vec3<float>(3900, -1000, 10)})
    for (int k = 0; k < kDirections; ++k) {
      const double z = 1 - (2 * k + 1) / double(kDirections);
      const double r = std::sqrt(1 - z * z);
      const Vec3<float> d(float(r * std::cos(golden * k)), float(r * std::sin(golden * k)),
                          float(z));
      RayHit hit;
      ASSERT_TRUE(bvh.intersect(o, d, 0.01f, 1e7f, &hit))
          << "from " << o.transpose() << " towards " << d.transpose();
    }
}

// Property: a landmark on the back face of a wall (here a free-standing partition) gets that
// face's normal: its point is 1 mm behind the back face.
TEST(FloorPlan, LandmarkOnTheBackFace) {
  const auto m = parseFloorPlan("wall 0 0 2000 0 1500 80\nlandmark 4 1000 -80 500\n", "p.txt");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->landmarks[0].position, Vec3<double>(1000, -81, 500));
}

// Property: each broken plan is refused with exactly this line.
TEST(FloorPlan, RefusesBrokenPlansNamingFileAndLine) {
  struct Case {
    std::string text, error;
  };
  const std::vector<Case> cases = {
      {kRoom + "door 1000 0 1800 0\n",
       "plan.txt:9: unknown keyword 'door' (expected 'wall' or 'landmark')"},
      {kRoom + "wall 0 0 1000 0\n",
       "plan.txt:9: expected 'wall X1 Y1 X2 Y2 HEIGHT [THICKNESS]', got 'wall 0 0 1000 0'"},
      {kRoom + "wall 0 0 1OOO 0 2000\n", "plan.txt:9: wall X2 '1OOO' is not a finite number"},
      {kRoom + "wall 0 0 nan 0 2000\n", "plan.txt:9: wall X2 'nan' is not a finite number"},
      {kRoom + "wall 0 0 200000 0 2000\n",
       "plan.txt:9: wall X2 '200000' must be -100000..100000 mm"},
      {kRoom + "wall 0 0 1000 0 0\n",
       "plan.txt:9: wall HEIGHT '0' must be > 0 and at most 100000 mm"},
      {kRoom + "wall 0 0 1000 0 -2000\n",
       "plan.txt:9: wall HEIGHT '-2000' must be > 0 and at most 100000 mm"},
      {kRoom + "wall 0 0 1000 0 2000 -5\n",
       "plan.txt:9: wall THICKNESS '-5' must be > 0 and at most 10000 mm"},
      {kRoom + "wall 5 5 5 5 2000\n",
       "plan.txt:9: wall from (5, 5) to (5, 5) has zero length (its ends must be at least 10 mm "
       "apart)"},
      {kRoom + "landmark 3 3000 1500\n",
       "plan.txt:9: expected 'landmark ID X Y Z [SQUARE_W SQUARE_H]', got 'landmark 3 3000 1500'"},
      {kRoom + "landmark 3 3000 1500 500 130\n",
       "plan.txt:9: expected 'landmark ID X Y Z [SQUARE_W SQUARE_H]', got 'landmark 3 3000 1500 "
       "500 130'"},
      {kRoom + "landmark L3 3000 1500 500\n",
       "plan.txt:9: landmark id 'L3' must be an integer 0..1000000"},
      {kRoom + "landmark 3 3000 1500 inf\n",
       "plan.txt:9: landmark 3 Z 'inf' is not a finite number"},
      {kRoom + "landmark 3 3000 1500 500 3 60\n",
       "plan.txt:9: landmark 3 SQUARE_W '3' must be 5..2000 mm"},
      {kRoom + "landmark 3 3000 1500 500 130 2001\n",
       "plan.txt:9: landmark 3 SQUARE_H '2001' must be 5..2000 mm"},
      {kRoom + "landmark 1 3000 1500 500\n",
       "plan.txt:9: duplicate landmark id 1 (first on line 7)"},
      {kRoom + "landmark 3 1500 1000 500\n",
       "plan.txt:9: landmark 3 (1500, 1000, 500) is not on any wall face (within 20 mm)"},
      {kRoom + "landmark 3 2970 1500 500\n",
       "plan.txt:9: landmark 3 (2970, 1500, 500) is not on any wall face (within 20 mm)"},
      {kRoom + "landmark 3 1400 0 500\n",  // in the door gap
       "plan.txt:9: landmark 3 (1400, 0, 500) is not on any wall face (within 20 mm)"},
      {kRoom + "landmark 3 3000 100 500\n",
       "plan.txt:9: landmark 3 target (260 x 120 mm) does not fit on the face of the wall on "
       "line 4"},
      {kRoom + "landmark 3 3000 1500 1960\n",
       "plan.txt:9: landmark 3 target (260 x 120 mm) does not fit on the face of the wall on "
       "line 4"},
      {kRoom + "landmark 3 3000 1200 560\n",
       "plan.txt:9: landmark 3 target overlaps that of landmark 1 (line 7)"},
      {"landmark 1 0 0 500\n", "plan.txt: no walls"},
      {"wall 0 0 1000 0 2000\n", "plan.txt: no landmarks"},
  };
  for (const Case& c : cases) {
    const auto m = parseFloorPlan(c.text, "plan.txt");
    EXPECT_EQ(m ? std::string("(accepted)") : m.error().message, c.error) << c.text;
  }
}

// A map folder under the temporary directory holding the given files.
class TempMapDir {
 public:
  explicit TempMapDir(const std::string& name)
      : dir_(fs::temp_directory_path() /
             ("syclop_floorplan_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempMapDir() { fs::remove_all(dir_); }
  void write(const char* file, const std::string& text) const {
    std::ofstream(dir_ / file, std::ios::binary) << text;
  }
  std::string path() const { return dir_.string(); }

 private:
  fs::path dir_;
};

// Property: loadMap and loadMapLandmarks read a folder's floorplan.txt; a folder that has
// scene.obj beside it is refused with one line naming the floor plan; a landmarks.csv beside it
// (a survey's) gives the landmark positions, and must name exactly the plan's landmarks.
TEST(FloorPlan, MapFolderIsOneKindOrTheOther) {
  const TempMapDir d("kinds");
  d.write("floorplan.txt", kRoom);
  const auto map = loadMap(d.path());
  ASSERT_TRUE(map) << map.error().message;
  EXPECT_EQ(map->landmarks.size(), 2u);
  const auto landmarks = loadMapLandmarks(d.path());
  ASSERT_TRUE(landmarks) << landmarks.error().message;
  EXPECT_EQ((*landmarks)[1].position, map->landmarks[1].position);

  const TempMapDir both("both_scene.obj");
  both.write("floorplan.txt", kRoom);
  both.write("scene.obj", "\n");
  const std::string expected = both.path() +
                               "/floorplan.txt: the folder also has scene.obj; a map is either a "
                               "floor plan (with, once surveyed, its landmarks.csv) or scene.obj "
                               "+ landmarks.csv";
  const auto refused = loadMap(both.path());
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().message, expected);
  const auto refusedLandmarks = loadMapLandmarks(both.path());
  ASSERT_FALSE(refusedLandmarks);
  EXPECT_EQ(refusedLandmarks.error().message, expected);

  const TempMapDir surveyed("surveyed");
  surveyed.write("floorplan.txt", kRoom);
  surveyed.write("landmarks.csv", "id,x,y,z\n2,1500.5,2001.25,561\n1,2999,1000,519.5\n");
  const auto fromSurvey = loadMap(surveyed.path());
  ASSERT_TRUE(fromSurvey) << fromSurvey.error().message;
  EXPECT_EQ(fromSurvey->landmarks[0].position, Vec3<double>(2999, 1000, 519.5));
  EXPECT_EQ(fromSurvey->landmarks[1].position, Vec3<double>(1500.5, 2001.25, 561));
  EXPECT_EQ(fromSurvey->scene.triangles.size(), map->scene.triangles.size());
  const auto surveyedLandmarks = loadMapLandmarks(surveyed.path());
  ASSERT_TRUE(surveyedLandmarks) << surveyedLandmarks.error().message;
  EXPECT_EQ((*surveyedLandmarks)[1].position, Vec3<double>(1500.5, 2001.25, 561));

  const TempMapDir missing("survey_missing");
  missing.write("floorplan.txt", kRoom);
  missing.write("landmarks.csv", "id,x,y,z\n2,1500.5,2001.25,561\n");
  const auto incomplete = loadMap(missing.path());
  ASSERT_FALSE(incomplete);
  EXPECT_EQ(incomplete.error().message, missing.path() + "/landmarks.csv: landmark 1 of " +
                                            missing.path() + "/floorplan.txt is missing");
  const TempMapDir extra("survey_extra");
  extra.write("floorplan.txt", kRoom);
  extra.write("landmarks.csv", "id,x,y,z\n1,1,2,3\n2,1,2,3\n7,1,2,3\n");
  const auto unknown = loadMapLandmarks(extra.path());
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message, extra.path() + "/landmarks.csv: landmark 7 is not in " +
                                         extra.path() + "/floorplan.txt");
}

// Property: rendered cleanly (4 x 4 supersampling, no blur or noise) from three floor positions
// of the small room at the sensor's height, each landmark's target is an X-corner that refines
// from 0.8 px off to within 0.15 px of the exact projection of the landmark point: the landmark
// point is the target's centre as drawn.
TEST(FloorPlan, LandmarkTargetsRenderAtTheirExactProjection) {
  const auto map = parseFloorPlan(kRoom + "landmark 3 500 0 500 150 70\n", "plan.txt");
  ASSERT_TRUE(map) << map.error().message;
  const Bvh bvh(map->scene);
  const Renderer renderer(test::paperSensorFile(), bvh);
  double worst = 0;
  for (const Vec3<double>& t : {Vec3<double>(1500, 1000, 511.5), Vec3<double>(1200, 800, 511.5),
                                Vec3<double>(1900, 1200, 511.5)}) {
    const Pose<double> pose{t, Vec3<double>(0, 0, 0.4)};
    const PoseTransform<double> transform(pose);
    for (const Landmark& l : map->landmarks) {
      Vec2<double> p;
      ASSERT_EQ(projectExact(renderer.model(), transform, l.position, &p), Visibility::kSeen)
          << "landmark " << l.id;
      RenderOptions o;
      const int i = int(std::lround(p.x()));
      const int j = int(std::lround(p.y()));
      o.window = {i - 14, j - 14, i + 14, j + 14};
      const Image img = renderer.render(pose, o);
      const auto c = refineXCorner(img.view(), p + Vec2<double>(0.6, -0.5));
      ASSERT_TRUE(c.has_value()) << "landmark " << l.id;
      EXPECT_TRUE(c->saddle) << "landmark " << l.id;
      const double e = (c->position - p).norm();
      EXPECT_LT(e, 0.15) << "landmark " << l.id << " from " << t.transpose();
      worst = std::max(worst, e);
    }
  }
  std::printf("floor-plan targets vs exact projection: worst %.4f px\n", worst);
}

// Property: the committed tape-room (board/maps/tape-room/floorplan.txt) loads as 17 landmarks
// on four walls, and from points of its central floor, at the sensor's height and a few
// headings, at least 10 of them are seen (exact model), 80..245 px from the image centre and at
// least 25 px from each other, so that none is confused with another.
TEST(FloorPlan, TapeRoomLandmarksAreSeenFromTheCentralFloor) {
  const Map& map = test::committedMap("tape-room");
  ASSERT_EQ(map.landmarks.size(), 17u);
  const SensorModel<double> model(test::paperSensorFile());
  const double u0 = model.params().u0;
  const double v0 = model.params().v0;
  int fewest = 16;
  double sepMin = 1e9;
  for (const auto& [x, y] : {std::pair{2000.0, 1500.0},
                             {1200.0, 1000.0},
                             {2800.0, 1000.0},
                             {1200.0, 2000.0},
                             {2800.0, 2000.0}})
    for (const double rz : {0.0, 1.3, -2.4}) {
      const PoseTransform<double> pose(
          Pose<double>{Vec3<double>(x, y, 511.5), Vec3<double>(0, 0, rz)});
      std::vector<Vec2<double>> seen;
      for (const Landmark& l : map.landmarks) {
        Vec2<double> p;
        if (projectExact(model, pose, l.position, &p) != Visibility::kSeen) continue;
        const double r = std::hypot(p.x() - u0, p.y() - v0);
        EXPECT_GE(r, 80) << "landmark " << l.id << " from " << x << ", " << y;
        EXPECT_LE(r, 245) << "landmark " << l.id << " from " << x << ", " << y;
        for (const Vec2<double>& q : seen) sepMin = std::min(sepMin, (q - p).norm());
        seen.push_back(p);
      }
      EXPECT_GE(seen.size(), 10u) << "from " << x << ", " << y << " heading " << rz;
      fewest = std::min(fewest, int(seen.size()));
    }
  std::printf("tape-room: at least %d of 17 landmarks seen, at least %.1f px apart\n", fewest,
              sepMin);
  EXPECT_GE(sepMin, 25);
}

}  // namespace
}  // namespace syclop
