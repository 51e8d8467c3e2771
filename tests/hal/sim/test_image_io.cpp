// Image files: PGM and PNG round-trip byte for byte, and truncated or malformed files are
// refused with one line naming the file and what is wrong.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "syclop/formats/image_io.hpp"

namespace syclop {
namespace {

namespace fs = std::filesystem;

std::string tempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("syclop_img_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

Image randomImage(int w, int h) {
  std::mt19937 rng(2);
  Image img(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) img.at(i, j) = std::uint8_t(rng() & 0xff);
  return img;
}

bool samePixels(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::equal(a.data(), a.data() + size_t(a.width()) * size_t(a.height()), b.data());
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string readError(const std::string& path) {
  const auto r = readImage(path);
  return r ? std::string("(accepted)") : r.error().message;
}

// Property: a 768 x 576 image of random bytes survives PGM and PNG unchanged.
TEST(ImageIo, RoundTripsPgmAndPng) {
  const Image img = randomImage(768, 576);
  for (const char* ext : {".pgm", ".png", ".PNG"}) {
    const std::string path = tempPath(std::string("round") + ext);
    ASSERT_TRUE(writeImage(path, img)) << ext;
    const auto back = readImage(path);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_TRUE(samePixels(img, *back)) << ext;
    fs::remove(path);
  }
  EXPECT_EQ(encodePgm(Image(3, 2, 7)), std::string("P5\n3 2\n255\n") + std::string(6, '\7'));
}

// Property: a PGM header may carry comments and any blanks between its fields.
TEST(ImageIo, ReadsPgmHeaderComments) {
  const auto img = decodePgm("P5 # made by hand\n 2\t# width\n1\n255\n\x01\x02", "x.pgm");
  ASSERT_TRUE(img) << img.error().message;
  EXPECT_EQ(img->width(), 2);
  EXPECT_EQ(img->at(1, 0), 2);
}

// Property: each bad file is refused with exactly this line; nothing is written under a name
// that is neither .pgm nor .png.
TEST(ImageIo, RefusesTruncatedAndMalformedFiles) {
  const Image img = randomImage(768, 576);
  const std::string pgm = tempPath("t.pgm");
  const std::string png = tempPath("t.png");
  const std::string bad = tempPath("bad");
  ASSERT_TRUE(writeImage(pgm, img));
  ASSERT_TRUE(writeImage(png, img));
  const std::string pgmBytes = slurp(pgm);
  const std::string pngBytes = slurp(png);

  spit(bad, pgmBytes.substr(0, 1000));
  EXPECT_EQ(readError(bad), bad + ": truncated PGM (985 of 442368 pixel bytes)");
  spit(bad, "P5\n768 576\n");
  EXPECT_EQ(readError(bad), bad + ": bad PGM header (expected width, height and maxval)");
  spit(bad, "P5\n768 x 576\n255\n");
  EXPECT_EQ(readError(bad), bad + ": bad PGM header (expected width, height and maxval)");
  spit(bad, "P5\n768 576\n65535\n" + std::string(100, '\0'));
  EXPECT_EQ(readError(bad),
            bad + ": PGM maxval 65535 not supported (8-bit images only, maxval 255)");
  spit(bad, "P5\n0 576\n255\n");
  EXPECT_EQ(readError(bad), bad + ": PGM size 0x576 out of range (1..16384)");
  spit(bad, "P2\n2 1\n255\n1 2\n");
  EXPECT_EQ(readError(bad), bad + ": not a PGM (P5) or PNG image");
  spit(bad, pngBytes.substr(0, pngBytes.size() / 2));
  EXPECT_EQ(readError(bad), bad + ": bad PNG: read beyond end of data");
  spit(bad, pngBytes.substr(0, 20));
  EXPECT_EQ(readError(bad), bad + ": bad PNG: read beyond end of data");
  EXPECT_EQ(readError(tempPath("missing")),
            tempPath("missing") + ": cannot open image file (No such file or directory)");

  const Status jpg = writeImage(tempPath("x.jpg"), img);
  ASSERT_FALSE(jpg);
  EXPECT_EQ(jpg.error().message,
            tempPath("x.jpg") + ": unknown image format (the name must end in .pgm or .png)");
  EXPECT_FALSE(fs::exists(tempPath("x.jpg")));
  const Status noDir = writeImage("/nonexistent-dir/x.pgm", img);
  ASSERT_FALSE(noDir);
  EXPECT_EQ(noDir.error().message,
            "/nonexistent-dir/x.pgm: cannot create a file in /nonexistent-dir (No such file or "
            "directory)");
  for (const std::string& p : {pgm, png, bad}) fs::remove(p);
}

// Property: with an expected size, an image of another size is refused from its header, before
// its pixels are decoded (so a truncated PGM of the wrong size is named for its size), and one of
// the expected size reads as without.
TEST(ImageIo, ExpectedSizeIsCheckedBeforeDecoding) {
  const Image img = randomImage(64, 48);
  const std::string pgm = tempPath("s.pgm");
  const std::string png = tempPath("s.png");
  ASSERT_TRUE(writeImage(pgm, img));
  ASSERT_TRUE(writeImage(png, img));
  const ImageSize expected{32, 48};
  const auto wrongPgm = readImage(pgm, expected);
  ASSERT_FALSE(wrongPgm);
  EXPECT_EQ(wrongPgm.error().message, pgm + ": PGM is 64x48, expected 32x48");
  const auto wrongPng = readImage(png, expected);
  ASSERT_FALSE(wrongPng);
  EXPECT_EQ(wrongPng.error().message, png + ": PNG is 64x48, expected 32x48");
  const auto truncated = decodePgm("P5\n64 48\n255\n", "t.pgm", expected);
  ASSERT_FALSE(truncated);
  EXPECT_EQ(truncated.error().message, "t.pgm: PGM is 64x48, expected 32x48");
  for (const std::string& p : {pgm, png}) {
    const auto right = readImage(p, ImageSize{64, 48});
    ASSERT_TRUE(right) << right.error().message;
    EXPECT_TRUE(samePixels(img, *right)) << p;
    fs::remove(p);
  }
}

}  // namespace
}  // namespace syclop
