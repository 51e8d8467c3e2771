// Map folders: the committed maps load, and every kind of broken map is refused with one line
// naming the file and the line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

const char* kObj = R"(# a unit quad
mtllib scene.mtl
v 0 0 0
v 1000 0 0
v 1000 0 1000
v 0 0 1000
usemtl white
f 1 2 3 4
)";
const char* kMtl = "newmtl white\nKd 0.9 0.8 0.7\n";
const char* kLandmarks = "id,x,y,z\n1,10,0,20\n2,500.5,0,-3\n";

// A map folder under the temporary directory with the given files (an empty text: no file).
class MapDir {
 public:
  MapDir(const std::string& name, const std::string& obj, const std::string& mtl,
         const std::string& landmarks)
      : dir_(fs::temp_directory_path() /
             ("syclop_map_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write("scene.obj", obj), write("scene.mtl", mtl), write("landmarks.csv", landmarks);
  }
  ~MapDir() { fs::remove_all(dir_); }
  std::string path() const { return dir_.string(); }
  std::string error() const {
    const auto r = loadMap(path());
    return r ? std::string("(accepted)") : r.error().message;
  }

 private:
  void write(const char* file, const std::string& text) {
    if (text.empty()) return;
    std::ofstream(dir_ / file, std::ios::binary) << text;
  }
  fs::path dir_;
};

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

// Property: a small map loads: the quad as two triangles, the albedo as Kd's mean, the
// landmarks in file order.
TEST(MapFile, LoadsAGoodMap) {
  const MapDir d("good", kObj, kMtl, kLandmarks);
  const auto m = loadMap(d.path());
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->scene.vertices.size(), 4u);
  EXPECT_EQ(m->scene.triangles.size(), 2u);
  ASSERT_EQ(m->scene.materials.size(), 1u);
  EXPECT_EQ(m->scene.materials[0].name, "white");
  EXPECT_NEAR(m->scene.materials[0].albedo, 0.8, 1e-6);
  ASSERT_EQ(m->landmarks.size(), 2u);
  EXPECT_EQ(m->landmarks[1].id, 2);
  EXPECT_EQ(m->landmarks[1].position, Vec3<double>(500.5, 0, -3));
}

// Property: with the 4-column header a landmark's target size is unknown (0); with the 6-column
// header it is read, in mm; both bounds of the range are accepted; CRLF line ends are fine.
TEST(MapFile, LandmarksWithAndWithoutTargetSize) {
  const auto plain = parseLandmarks("id,x,y,z\n3,1,2,3\n", "a.csv");
  ASSERT_TRUE(plain) << plain.error().message;
  ASSERT_EQ(plain->size(), 1u);
  EXPECT_EQ((*plain)[0].squareWidthMm, 0);
  EXPECT_EQ((*plain)[0].squareHeightMm, 0);
  const auto sized = parseLandmarks(
      "id,x,y,z,square_w,square_h\r\n3,1,2,3,130,60\r\n4, 5, 6, 7, 5, 2000\r\n", "b.csv");
  ASSERT_TRUE(sized) << sized.error().message;
  ASSERT_EQ(sized->size(), 2u);
  EXPECT_EQ((*sized)[0].position, Vec3<double>(1, 2, 3));
  EXPECT_EQ((*sized)[0].squareWidthMm, 130);
  EXPECT_EQ((*sized)[0].squareHeightMm, 60);
  EXPECT_EQ((*sized)[1].id, 4);
  EXPECT_EQ((*sized)[1].squareWidthMm, 5);
  EXPECT_EQ((*sized)[1].squareHeightMm, 2000);
}

// A building's map holds up to 4096 landmarks (issue 13); the 4097th is refused on its line.
TEST(MapFile, HoldsUpTo4096Landmarks) {
  std::string csv = "id,x,y,z\n";
  for (std::size_t i = 0; i < kMaxMapLandmarks; ++i)
    csv += std::to_string(i) + "," + std::to_string(100 * (i % 64)) + "," +
           std::to_string(100 * (i / 64)) + ",500\n";
  const auto full = parseLandmarks(csv, "l.csv");
  ASSERT_TRUE(full) << full.error().message;
  EXPECT_EQ(full->size(), kMaxMapLandmarks);
  const auto over = parseLandmarks(csv + "5000,1,2,3\n", "l.csv");
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().message, "l.csv:4098: landmark 5000: a map holds at most 4096 landmarks");
}

// Property: each broken map is refused with exactly this line.
TEST(MapFile, RefusesBrokenMapsNamingFileAndLine) {
  struct Case {
    const char* name;
    std::string obj, mtl, landmarks, error;  // error after "<dir>/"
  };
  const std::vector<Case> cases = {
      {"no_obj", "", kMtl, kLandmarks,
       "scene.obj: cannot open scene file (No such file or directory)"},
      {"no_mtl", kObj, "", kLandmarks,
       "scene.mtl: cannot open material file (No such file or directory)"},
      {"no_csv", kObj, kMtl, "",
       "landmarks.csv: cannot open landmarks file (No such file or directory)"},
      {"bad_index", replaced(kObj, "f 1 2 3 4", "f 1 2 3 9"), kMtl, kLandmarks,
       "scene.obj:8: face index '9' out of range (4 vertices so far)"},
      {"zero_index", replaced(kObj, "f 1 2 3 4", "f 0 1 2"), kMtl, kLandmarks,
       "scene.obj:8: face index '0' out of range (4 vertices so far)"},
      {"nan_vertex", replaced(kObj, "v 1000 0 0", "v 1000 nan 0"), kMtl, kLandmarks,
       "scene.obj:4: vertex must be three finite coordinates, got 'v 1000 nan 0'"},
      {"short_vertex", replaced(kObj, "v 1000 0 0", "v 1000 0"), kMtl, kLandmarks,
       "scene.obj:4: vertex must be three finite coordinates, got 'v 1000 0'"},
      {"no_usemtl", replaced(kObj, "usemtl white\n", ""), kMtl, kLandmarks,
       "scene.obj:7: face before any 'usemtl'"},
      {"unknown_material", replaced(kObj, "usemtl white", "usemtl red"), kMtl, kLandmarks,
       "scene.obj:7: unknown material 'red' (not in scene.mtl)"},
      {"no_faces", replaced(kObj, "f 1 2 3 4\n", ""), kMtl, kLandmarks, "scene.obj: no faces"},
      {"bad_kd", kObj, "newmtl white\nKd 1.5 1 1\n", kLandmarks,
       "scene.mtl:2: Kd of material 'white' must be three numbers in 0..1, got 'Kd 1.5 1 1'"},
      {"no_kd", kObj, "newmtl white\nNs 10\n", kLandmarks,
       "scene.mtl:1: material 'white' has no Kd"},
      {"no_landmarks", kObj, kMtl, "id,x,y,z\n", "landmarks.csv: no landmarks"},
      {"bad_header", kObj, kMtl, "id;x;y;z\n1,0,0,0\n",
       "landmarks.csv:1: header must be 'id,x,y,z' or 'id,x,y,z,square_w,square_h'"},
      {"duplicate_id", kObj, kMtl, "id,x,y,z\n1,0,0,0\n2,1,1,1\n1,2,2,2\n",
       "landmarks.csv:4: duplicate landmark id 1 (first on line 2)"},
      {"bad_number", kObj, kMtl, "id,x,y,z\n1,0,abc,0\n",
       "landmarks.csv:2: landmark 1: 'abc' is not a finite number (expected id,x,y,z in mm)"},
      {"nan_landmark", kObj, kMtl, "id,x,y,z\n1,0,0,nan\n",
       "landmarks.csv:2: landmark 1: 'nan' is not a finite number (expected id,x,y,z in mm)"},
      {"bad_id", kObj, kMtl, "id,x,y,z\nA,0,0,0\n",
       "landmarks.csv:2: landmark id 'A' must be an integer 0..1000000"},
      {"sizes_without_header", kObj, kMtl, "id,x,y,z\n1,0,0,0,130,60\n",
       "landmarks.csv:2: landmark 1: expected 3 numbers, got 5 (expected id,x,y,z in mm)"},
      {"sizes_missing", kObj, kMtl, "id,x,y,z,square_w,square_h\n1,0,0,0\n",
       "landmarks.csv:2: landmark 1: expected 5 numbers, got 3 (expected "
       "id,x,y,z,square_w,square_h in mm)"},
      {"size_not_a_number", kObj, kMtl, "id,x,y,z,square_w,square_h\n7,0,0,0,130,inf\n",
       "landmarks.csv:2: landmark 7: 'inf' is not a finite number (expected "
       "id,x,y,z,square_w,square_h in mm)"},
      {"size_too_small", kObj, kMtl, "id,x,y,z,square_w,square_h\n7,0,0,0,130,60\n8,1,1,1,4.5,60\n",
       "landmarks.csv:3: landmark 8: square_w = 4.5: a target square must be 5..2000 mm"},
      {"size_too_large", kObj, kMtl, "id,x,y,z,square_w,square_h\n7,0,0,0,130,2500\n",
       "landmarks.csv:2: landmark 7: square_h = 2500: a target square must be 5..2000 mm"},
      {"size_negative", kObj, kMtl, "id,x,y,z,square_w,square_h\n7,0,0,0,-130,60\n",
       "landmarks.csv:2: landmark 7: square_w = -130: a target square must be 5..2000 mm"},
  };
  for (const Case& c : cases) {
    const MapDir d(c.name, c.obj, c.mtl, c.landmarks);
    EXPECT_EQ(d.error(), d.path() + "/" + c.error) << c.name;
  }
}

// Property: the committed maps load: paper-lab with landmarks 1..12 on its blocks' faces (1 mm
// in front of x = 3500, y = 2000 and y = 0), calib-box with its materials.
TEST(MapFile, CommittedMapsLoad) {
  const auto lab = loadMap(SYCLOP_SOURCE_DIR "/board/maps/paper-lab");
  ASSERT_TRUE(lab) << lab.error().message;
  EXPECT_GT(lab->scene.triangles.size(), 10000u);
  ASSERT_EQ(lab->landmarks.size(), 12u);
  for (int k = 0; k < 12; ++k) {
    const Landmark& l = lab->landmarks[size_t(k)];
    EXPECT_EQ(l.id, k + 1);
    const double x = l.position.x();
    const double y = l.position.y();
    EXPECT_TRUE(x == 3499 || y == 1999 || y == 1) << "landmark " << l.id;
    EXPECT_GT(l.position.z(), 400);
    EXPECT_LT(l.position.z(), 700);
    EXPECT_EQ(l.squareWidthMm, 130) << "landmark " << l.id;
    EXPECT_EQ(l.squareHeightMm, 60) << "landmark " << l.id;
  }
  const auto box = loadMap(SYCLOP_SOURCE_DIR "/board/maps/calib-box");
  ASSERT_TRUE(box) << box.error().message;
  std::vector<std::string> names;
  for (const Material& m : box->scene.materials) names.push_back(m.name);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"box", "mark", "pattern_black", "pattern_white"}));
}

}  // namespace
}  // namespace syclop
