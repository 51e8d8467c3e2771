// Number parsing for arguments and stdin lines: finite numbers only, exact field counts.
#include <gtest/gtest.h>

#include "syclop/formats/text_parse.hpp"

namespace syclop {
namespace {

// Property: decimal and exponent forms parse; empty, partial, nan/inf and hex-like text do not.
TEST(TextParse, FiniteNumbers) {
  EXPECT_EQ(parseFinite("1.5"), 1.5);
  EXPECT_EQ(parseFinite("-2e-3"), -2e-3);
  EXPECT_EQ(parseFinite("+7"), 7.0);
  for (const char* bad : {"", "1.5x", "nan", "inf", "-inf", "1,5", " 1", "0x10", "--1", "+"})
    EXPECT_FALSE(parseFinite(bad).has_value()) << bad;
}

// Property: a list splits on its separator (or runs of blanks) and needs exactly N numbers;
// the reason says what was wrong.
TEST(TextParse, Lists) {
  double v[3];
  std::string why;
  ASSERT_TRUE(parseNumberList("  1 \t2   3 ", ' ', v, &why));
  EXPECT_EQ(v[2], 3.0);
  ASSERT_TRUE(parseNumberList("1, 2,3", ',', v, &why));
  EXPECT_EQ(v[1], 2.0);
  EXPECT_FALSE(parseNumberList("1 2", ' ', v, &why));
  EXPECT_EQ(why, "expected 3 numbers, got 2");
  EXPECT_FALSE(parseNumberList("1 2 3 4", ' ', v, &why));
  EXPECT_EQ(why, "expected 3 numbers, got 4");
  EXPECT_FALSE(parseNumberList("1,,3", ',', v, &why));
  EXPECT_EQ(why, "'' is not a finite number");
  EXPECT_FALSE(parseNumberList("1 nan 3", ' ', v, &why));
  EXPECT_EQ(why, "'nan' is not a finite number");
  EXPECT_FALSE(parseNumberList("", ' ', v, &why));
  EXPECT_EQ(why, "expected 3 numbers, got 0");
}

// Property: a number is quoted in its shortest form, which reads back exactly.
TEST(TextParse, FormatsNumbersShortest) {
  EXPECT_EQ(formatNumber(130), "130");
  EXPECT_EQ(formatNumber(100000), "100000");
  EXPECT_EQ(formatNumber(-0.0), "0");
  EXPECT_EQ(formatNumber(1e300), "1e+300");
  EXPECT_EQ(formatNumber(-4.5), "-4.5");
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(parseFinite(formatNumber(1.0 / 3)), 1.0 / 3);
}

// Property: text quoted in a message stays on one line and short, whatever it holds.
TEST(TextParse, PrintableKeepsMessagesOnOneLine) {
  EXPECT_EQ(printable("camera.au"), "camera.au");
  EXPECT_EQ(printable(std::string("a\nb\tc\0d", 7)), "a\\x0ab\\x09c\\x00d");
  EXPECT_EQ(printable("caf\xc3\xa9"), "caf\xc3\xa9");  // UTF-8 is kept as it is
  EXPECT_EQ(printable(std::string(100, 'x'), 10), "xxxxxxxxxx...");
}

}  // namespace
}  // namespace syclop
