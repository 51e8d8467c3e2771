// The known bad inputs of issue 16 that reach a start-up file parser: each is refused with one
// line naming the file and what is wrong, before it can crash, hang or allocate without bound.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "syclop/formats/camera_file.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/pattern_file.hpp"
#include "syclop/formats/sensor_file.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/truth_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop {
namespace {

const std::string kCorpus = SYCLOP_SOURCE_DIR "/tests/fuzz/corpus/";

std::string contentsOf(const std::string& path) {
  Result<std::string> text = readTextFile(path, "test input");
  EXPECT_TRUE(text) << text.error().message;
  return text ? *text : std::string();
}

template <typename T>
std::string errorOf(const Result<T>& r) {
  return r ? std::string("(accepted)") : r.error().message;
}

// A fresh folder under the test's temporary directory, removed at the end of the test.
class Folder {
 public:
  explicit Folder(const std::string& name) : path_(testing::TempDir() + "/" + name) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~Folder() { std::filesystem::remove_all(path_); }
  const std::string& path() const { return path_; }
  void write(const std::string& file, const std::string& text) const {
    std::ofstream(path_ + "/" + file, std::ios::binary) << text;
  }
  void link(const std::string& file, const std::string& target) const {
    std::filesystem::create_symlink(target, path_ + "/" + file);
  }

 private:
  std::string path_;
};

// Property: /dev/zero (an endless read) is refused, before reading, by every start-up reader,
// named directly or through a symbolic link where the reader builds the name itself.
TEST(HostileInputs, DevZeroIsRefusedByEveryReader) {
  const std::string zero = "/dev/zero";
  const std::string notRegular = "not a regular file";
  EXPECT_NE(errorOf(loadSensorFile(zero)).find(notRegular), std::string::npos);
  EXPECT_NE(errorOf(loadPatternFile(zero)).find(notRegular), std::string::npos);
  EXPECT_NE(errorOf(loadCameraFile(zero)).find(notRegular), std::string::npos);
  EXPECT_NE(errorOf(loadLandmarks(zero)).find(notRegular), std::string::npos);
  EXPECT_NE(errorOf(loadSceneObj(zero)).find(notRegular), std::string::npos);
  EXPECT_NE(errorOf(readImage(zero)).find(notRegular), std::string::npos);

  const Folder folder("hostile-dev-zero");
  folder.link("truth.csv", zero);
  EXPECT_EQ(errorOf(loadTruth(folder.path())),
            folder.path() + "/truth.csv: not a regular file (a truth file must be one)");
  folder.write("scene.obj", "mtllib scene.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n");
  folder.link("scene.mtl", zero);
  EXPECT_EQ(errorOf(loadSceneObj(folder.path() + "/scene.obj")),
            folder.path() + "/scene.mtl: not a regular file (a material file must be one)");
}

// The error parseSceneObj gives for a map_obj seed (fuzz_map_obj's input: the OBJ text, a NUL,
// the MTL text), read as m/scene.obj.
std::string sceneSeedError(const std::string& seed) {
  const std::string input = contentsOf(kCorpus + "map_obj/" + seed);
  const std::size_t split = input.find('\0');
  if (split == std::string::npos) return "(no NUL between OBJ and MTL in " + seed + ")";
  const auto mtl = [&](const std::string&) -> Result<std::string> {
    return input.substr(split + 1);
  };
  return errorOf(parseSceneObj(input.substr(0, split), "m/scene.obj", mtl));
}

// Property: a vertex finite in double but beyond float (1e39), which once made the BVH build
// write out of bounds, is refused with its line.
TEST(HostileInputs, MapVertexBeyondTheCoordinateRange) {
  EXPECT_EQ(sceneSeedError("vertex_1e39.obj_mtl"),
            "m/scene.obj:5: vertex coordinate 1e39 out of range (|x|, |y|, |z| <= 100000 mm)");
}

// Property: a lone carriage return inside a vertex line, which tinyobjloader takes as a line
// break (so its "v" has no coordinates and is no vertex) where the scan does not, leaves a face
// referring past the vertices as read: refused, not handed to the BVH (found by fuzz_map_obj).
TEST(HostileInputs, LoneCarriageReturnInAVertexLine) {
  EXPECT_EQ(sceneSeedError("crash_lone_carriage_return.obj_mtl"),
            "m/scene.obj: a face refers to vertex 3 of 2 as read (a carriage return inside a "
            "line?)");
}

// Property: a comment after a newmtl name, which tinyobjloader takes as part of the name, is
// refused instead of crashing the lookup of the material (found by fuzz_map_obj); without it the
// same scene loads.
TEST(HostileInputs, CommentAfterAMaterialName) {
  const std::string obj = "mtllib scene.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl box\nf 1 2 3\n";
  const auto mtlWith = [](const std::string& text) {
    return [text](const std::string&) -> Result<std::string> { return text; };
  };
  EXPECT_EQ(errorOf(parseSceneObj(obj, "m/scene.obj", mtlWith("newmtl box # walls\nKd 1 1 1\n"))),
            "m/scene.mtl: material 'box # walls' is not a 'newmtl NAME' line as written (a "
            "comment after the name?)");
  EXPECT_TRUE(parseSceneObj(obj, "m/scene.obj", mtlWith("newmtl box\nKd 1 1 1\n")));
}

// Property: a TOML file whose syntax error or unknown key holds a line break is still refused
// in one line (the syntax error was found by fuzz_pattern; the key is the same class).
TEST(HostileInputs, TomlErrorsStayOnOneLine) {
  const std::string syntax = errorOf(
      parsePatternFile(contentsOf(kCorpus + "pattern/crash_syntax_error_newline.toml"), "p.toml"));
  EXPECT_EQ(syntax.rfind("p.toml:9: TOML syntax error: ", 0), 0u) << syntax;
  EXPECT_EQ(syntax.find('\n'), std::string::npos) << syntax;
  EXPECT_EQ(errorOf(parseCameraFile("\"gain\\nx\" = 1\n", "c.toml")).substr(0, 40),
            "c.toml:1: key 'gain\\x0ax': unknown key (");
  EXPECT_EQ(errorOf(parseSensorFile("[camera]\n\"a\\nb\" = 1\n", "s.toml")),
            "s.toml:2: unknown key 'camera.a\\x0ab'");
}

// Property: an integer beyond 2^53 where a number goes, which toml++ will not give as a double,
// is refused by the key's range instead of throwing bad_optional_access (found by fuzz_camera).
TEST(HostileInputs, TomlIntegerBeyondDoublePrecision) {
  const std::string camera = errorOf(parseCameraFile("exposure = 92233720368547758\n", "c.toml"));
  EXPECT_EQ(camera.rfind("c.toml:1: key 'exposure' = 92233720368547758: must be ", 0), 0u)
      << camera;
  std::string huge = contentsOf(kCorpus + "sensor/syclop-paper.toml");
  huge.replace(huge.find("au = 1015.75"), 12, "au = 9007199254740993");
  EXPECT_EQ(errorOf(parseSensorFile(huge, "s.toml")),
            "s.toml:4: key 'camera.au' = 9007199254740993: must be within +-1000000");
}

// Property: a landmark 10 km away (once an 18 TB allocation at start-up) or at 1e300 (once a
// base nothing could use) is refused with its line.
TEST(HostileInputs, LandmarkBeyondTheCoordinateRange) {
  EXPECT_EQ(errorOf(parseLandmarks("id,x,y,z\n1,1e7,0,500\n", "l.csv")),
            "l.csv:2: landmark 1: coordinate 10000000 out of range (|x|, |y|, |z| <= 100000 mm)");
  EXPECT_EQ(errorOf(parseLandmarks("id,x,y,z\n1,0,1e300,500\n", "l.csv")),
            "l.csv:2: landmark 1: coordinate 1e+300 out of range (|x|, |y|, |z| <= 100000 mm)");
}

// Property: landmarks within the coordinate range but 200 m apart, with no base file, are
// refused before the in-memory base (7.2 GB here, which syclopd once started to build) is
// allocated.
TEST(HostileInputs, InMemoryBaseOfAVastMapIsRefusedBeforeBuilding) {
  const Folder map("vast-map");
  map.write("landmarks.csv",
            "id,x,y,z,square_w,square_h\n1,0,0,500,130,60\n2,99000,0,500,130,60\n"
            "3,0,99000,500,130,60\n4,-99000,-99000,500,130,60\n");
  const std::string message = errorOf(loadLocalizer(
      std::string(SYCLOP_SOURCE_DIR) + "/board/sensors/syclop-paper.toml", map.path(), ""));
  EXPECT_EQ(message.rfind(map.path() + " (its landmarks' extent, no base file): a base of ", 0), 0u)
      << message;
  EXPECT_NE(message.find("more than the 1 GB allowed"), std::string::npos) << message;
}

// Property: columns and rows beyond the documented range, among them a 64-bit value that
// narrowed to int would read as the committed pattern's 22, are refused with their line.
TEST(HostileInputs, PatternColumnsAndRowsHuge) {
  const std::string error =
      errorOf(parsePatternFile(contentsOf(kCorpus + "pattern/columns_rows_huge.toml"), "p.toml"));
  EXPECT_EQ(error, "p.toml:23: key 'pattern.columns': must be 3..1000");
}

// Property: a 68-byte PNG whose header claims 16384x16384 is refused before its 256 MB of
// pixels are allocated: its bytes cannot inflate to that many rows.
TEST(HostileInputs, ForgedPngHeaderIsRefusedBeforeDecoding) {
  const std::string bytes = contentsOf(kCorpus + "image/forged_16384x16384.png");
  EXPECT_EQ(errorOf(decodeImage(bytes, "f.png")),
            "f.png: PNG header says 16384x16384 but its 68 bytes cannot hold that many pixels "
            "(truncated or forged file)");
}

// Property: truth rows with a frame number beyond int, a position beyond the map range, or a
// repeated frame are refused with their line.
TEST(HostileInputs, TruthValuesOutOfRange) {
  const std::string header = "frame,x,y,z,rx,ry,rz\n";
  EXPECT_EQ(errorOf(parseTruth(header + "2147483648,0,0,0,0,0,0\n", "d", "t.csv")),
            "t.csv:2: frame must be a whole number 0..99999");
  EXPECT_EQ(errorOf(parseTruth(header + "1,1e308,0,0,0,0,0\n", "d", "t.csv")),
            "t.csv:2: pose value 1e+308 out of range (|x|, |y|, |z| <= 100000 mm)");
  EXPECT_EQ(errorOf(parseTruth(header + "1,0,0,0,0,0,0\n1,5,0,0,0,0,0\n", "d", "t.csv")),
            "t.csv:3: duplicate frame 1");
}

}  // namespace
}  // namespace syclop
