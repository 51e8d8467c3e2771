// The image-base file: what is written maps back identically, and every kind of damaged or
// mismatched file is refused with the stated error.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>

#include "syclop/formats/base_file.hpp"

namespace syclop {
namespace {

struct Fixture {
  SensorParams<double> sensor;
  std::vector<Landmark> landmarks = {
      {1, {3499, 1420, 545}}, {2, {700, 1999, 520}}, {3, {1300, 1, 500}}};
  BaseGrid grid = gridForArea(500, 1500, 500, 1500, 500, 511.5, 8);
  std::vector<BaseEntry16> entries;
  BaseFileInfo info;
  Fixture() {
    entries.resize(grid.entryCount());
    buildBaseEntries(SensorModel<double>(sensor), landmarks, grid, 0, entries.size(),
                     entries.data());
    info = {grid, int(landmarks.size()), sensorDigest(sensor), landmarkDigest(landmarks)};
  }
  std::string write(const std::string& name) const {
    const std::string path = testing::TempDir() + "/" + name;
    EXPECT_TRUE(writeBaseFile(path, info, entries));
    return path;
  }
};

std::vector<unsigned char> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<unsigned char>& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
}

// Property: a written base maps back with the same grid, counts and entries, and its entries
// are the exact projections (spot check: a seen slot is inside the image).
TEST(BaseFile, RoundTrip) {
  Fixture f;
  const std::string path = f.write("round.base");
  auto base = MappedBase::open(path, f.info.sensorDigest, f.info.landmarkDigest);
  ASSERT_TRUE(base) << base.error().message;
  const ImageBaseView v = base->view();
  EXPECT_EQ(v.grid.nx, 2);
  EXPECT_EQ(v.grid.ny, 2);
  EXPECT_EQ(v.grid.orientations, 8);
  EXPECT_DOUBLE_EQ(v.grid.x0, 750);
  EXPECT_EQ(v.landmarkCount, 3);
  ASSERT_EQ(v.entries.size(), f.entries.size());
  int seen = 0;
  for (size_t e = 0; e < v.entries.size(); ++e)
    for (int s = 0; s < kEntryPoints; ++s) {
      EXPECT_EQ(v.entries[e].p[s].x, f.entries[e].p[s].x);
      EXPECT_EQ(v.entries[e].p[s].y, f.entries[e].p[s].y);
      seen += isSeen(v.entries[e].p[s]);
    }
  EXPECT_GT(seen, 40);  // most of the 3 x 32 landmark slots
  EXPECT_EQ(bytesOf(path).size(), kBaseHeaderSize + 32 * 64 + 4);
}

// Property: each damage or mismatch gives exactly the stated error.
TEST(BaseFile, DamagedOrForeignBasesAreRefused) {
  Fixture f;
  const std::string good = f.write("good.base");
  const std::vector<unsigned char> bytes = bytesOf(good);
  const std::string path = testing::TempDir() + "/bad.base";
  struct Case {
    std::function<void(std::vector<unsigned char>&)> damage;
    std::string error;
  };
  const std::vector<Case> cases = {
      {[](auto& b) { b[0] = 'X'; }, ": not an image base (wrong magic)"},
      {[](auto& b) { b[8] = 2; }, ": base format version 2, this build reads 1"},
      {[](auto& b) { b.resize(b.size() - 70); },
       ": size 2110 bytes does not match 32 entries (truncated or padded file)"},
      {[](auto& b) { b.push_back(0); },
       ": size 2181 bytes does not match 32 entries (truncated or padded file)"},
      {[](auto& b) { b.resize(40); }, ": too short for an image base (40 bytes)"},
      {[](auto& b) { b[kBaseHeaderSize + 100] ^= 1; }, ": CRC mismatch (corrupt file)"},
      {[](auto& b) { b[72] = 9; }, ": entry count does not match the grid"},
      {[](auto& b) { b[76] = 17; }, ": landmark count out of range"},
  };
  for (const Case& c : cases) {
    std::vector<unsigned char> b = bytes;
    c.damage(b);
    writeBytes(path, b);
    const auto r = MappedBase::open(path, f.info.sensorDigest, f.info.landmarkDigest);
    ASSERT_FALSE(r) << c.error;
    EXPECT_EQ(r.error().message, path + c.error);
  }
  auto other = MappedBase::open(good, f.info.sensorDigest ^ 1, f.info.landmarkDigest);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message,
            good +
                ": built for another sensor (digest mismatch): rebuild it with `syclop base "
                "build` for this sensor file");
  other = MappedBase::open(good, f.info.sensorDigest, f.info.landmarkDigest + 1);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message, good + ": built for another map (landmark digest mismatch)");
  other = MappedBase::open("/nonexistent.base", 0, 0);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message, "/nonexistent.base: cannot open image base");
}

// Property: the digests change with any parameter or landmark, so a base follows its sensor.
TEST(BaseFile, DigestsFollowTheirInputs) {
  Fixture f;
  SensorParams<double> s = f.sensor;
  s.k1 *= 1.0000001;
  EXPECT_NE(sensorDigest(s), sensorDigest(f.sensor));
  std::vector<Landmark> l = f.landmarks;
  l[2].position.z() += 0.001;
  EXPECT_NE(landmarkDigest(l), landmarkDigest(f.landmarks));
  EXPECT_EQ(landmarkDigest(f.landmarks), landmarkDigest(Fixture().landmarks));
}

// Property: a failed write leaves an existing base untouched.
TEST(BaseFile, FailedWriteKeepsTheOldFile) {
  Fixture f;
  const std::string path = f.write("keep.base");
  const auto before = bytesOf(path);
  BaseFileInfo wrong = f.info;
  wrong.grid.nx = 3;  // entries no longer match the grid
  const Status s = writeBaseFile(path, wrong, f.entries);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, path + ": 32 entries for a grid of 48");
  EXPECT_EQ(bytesOf(path), before);
}

}  // namespace
}  // namespace syclop
