// The image-base file: what is written maps back identically, and every kind of damaged or
// mismatched file is refused with the stated error.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>

#include <zlib.h>

#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/formats/base_file.hpp"

namespace syclop {
namespace {

struct Fixture {
  SensorParams<double> sensor;
  std::vector<Landmark> landmarks = {
      {1, {3499, 1420, 545}}, {2, {700, 1999, 520}}, {3, {1300, 1, 500}}};
  BaseGrid grid = gridForArea(500, 1500, 500, 1500, 500, 511.5, 8);
  BaseGrid cells = gridForArea(500, 1500, 500, 1500, 500, 511.5, 1);
  ImageBase base;
  BaseFileInfo info;
  Fixture() {
    const SensorModel<double> model(sensor);
    base = buildImageBase(model, landmarks, grid, cells, imageSight(model));
    info.sensorDigest = sensorDigest(sensor);
    info.landmarkDigest = landmarkDigest(landmarks);
  }
  std::string write(const std::string& name) const {
    const std::string path = testing::TempDir() + "/" + name;
    EXPECT_TRUE(writeBaseFile(path, info.sensorDigest, info.landmarkDigest, base.view()));
    return path;
  }
};

// The CRC the file ends with, recomputed after a change (to reach the checks behind it).
void fixCrc(std::vector<unsigned char>& b) {
  const std::size_t body = b.size() - 4;
  const auto crc = std::uint32_t(crc32(crc32(0L, Z_NULL, 0), b.data(), uInt(body)));
  std::memcpy(b.data() + body, &crc, 4);
}

std::vector<unsigned char> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<unsigned char>& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
}

// Property: a written base maps back with the same grids, counts, entries and landmarks, and its
// entries are the exact projections of the landmarks their slots name.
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
  EXPECT_EQ(v.cells.nx, 2);
  EXPECT_DOUBLE_EQ(v.cells.step, 500);
  EXPECT_EQ(v.landmarkCount, 3);
  ASSERT_EQ(v.entries.size(), 4u);
  ASSERT_EQ(v.cellSlots.size(), 4u);
  const SensorModel<double> model(f.sensor);
  int seen = 0;
  for (size_t e = 0; e < v.entries.size(); ++e) {
    EXPECT_EQ(v.slots[e].id, f.base.slots[e].id);
    EXPECT_EQ(v.cellSlots[e].id, f.base.cellSlots[e].id);
    for (int s = 0; s < kEntryPoints; ++s) {
      const Point16 q = v.entries[e].p[s];
      EXPECT_EQ(q.x, f.base.entries[e].p[s].x);
      EXPECT_EQ(q.y, f.base.entries[e].p[s].y);
      if (!isSeen(q)) continue;
      ++seen;
      Vec2<double> px;
      ASSERT_EQ(projectExact(model, PoseTransform<double>(v.grid.pose(e)),
                             f.landmarks[v.slots[e].id[s]].position, &px),
                Visibility::kSeen);
      EXPECT_NEAR(toPixels(q.x), px.x(), 0.04);
      EXPECT_NEAR(toPixels(q.y), px.y(), 0.04);
    }
  }
  EXPECT_GE(seen, 10);  // most of the 3 x 4 landmark slots
  EXPECT_EQ(bytesOf(path).size(), kBaseHeaderSize + 4 * 64 + 4 * 32 + 4 * 32 + 4);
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
      {[](auto& b) { b[8] = 1; },
       ": base format version 1, this build reads version 2: rebuild it with `syclop base "
       "build`"},
      {[](auto& b) { b.resize(b.size() - 70); },
       ": size 574 bytes does not match 4 positions and 4 cells (truncated or padded file)"},
      {[](auto& b) { b.push_back(0); },
       ": size 645 bytes does not match 4 positions and 4 cells (truncated or padded file)"},
      {[](auto& b) { b.resize(40); }, ": too short for an image base (40 bytes)"},
      {[](auto& b) { b[kBaseHeaderSize + 100] ^= 1; }, ": CRC mismatch (corrupt file)"},
      {[](auto& b) { b[64] = 3; }, ": position count does not match the grid"},
      {[](auto& b) { b[76] = 0x01, b[77] = 0x10; }, ": landmark count out of range"},
      // Past the CRC: a slot naming landmark 3 of 3, two slots out of order, a point in an
      // unused slot, a cell naming a landmark twice.
      {[](auto& b) { b[kBaseHeaderSize + 4 * 64] = 3, fixCrc(b); },
       ": position 0 holds invalid points or landmarks"},
      {[](auto& b) {
         b[kBaseHeaderSize + 4 * 64 + 2] = 0, b[kBaseHeaderSize + 4 * 64 + 3] = 0, fixCrc(b);
       },
       ": position 0 holds invalid points or landmarks"},
      {[](auto& b) { std::memset(&b[kBaseHeaderSize + 60], 0, 4), fixCrc(b); },
       ": position 0 holds invalid points or landmarks"},
      {[](auto& b) {
         std::memcpy(&b[kBaseHeaderSize + 4 * 96 + 2], &b[kBaseHeaderSize + 4 * 96], 2), fixCrc(b);
       },
       ": cell 0 holds invalid landmarks"},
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
  ImageBaseView wrong = f.base.view();
  wrong.grid.nx = 3;  // entries no longer match the grid
  const Status s = writeBaseFile(path, f.info.sensorDigest, f.info.landmarkDigest, wrong);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, path + ": the base's arrays do not match its grids");
  EXPECT_EQ(bytesOf(path), before);
}

}  // namespace
}  // namespace syclop
