// The crack file format: parsing, errors with line numbers, and an exact round trip.
#include "geometry/crack_file.h"

#include <gtest/gtest.h>

using namespace pericrack;

TEST(CrackFile, ParsesBothKindsAndComments)
{
  std::vector<CrackRect> c;
  const std::string text = "# notches\nsegment 0 0 1 0 -1 1  # trailing\n\n"
                           "plane 0 0 0  0 0 1  1 0 0  2 3\n";
  ASSERT_EQ(parse_crack_text(text, c), "");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_TRUE(c[0].is_segment);
  EXPECT_DOUBLE_EQ(c[1].hv, 1.5);
}

TEST(CrackFile, ErrorsNameTheLine)
{
  std::vector<CrackRect> c;
  EXPECT_EQ(parse_crack_text("segment 0 0 1 0 -1 1\nsegment 0 0 1\n", c).rfind("line 2:", 0), 0u);
  c.clear();
  const std::string bad = parse_crack_text("\n\nplane 0 0 0 0 0 1 1 0 0 1 x\n", c);
  EXPECT_EQ(bad.rfind("line 3:", 0), 0u);
  EXPECT_NE(bad.find("'x'"), std::string::npos);
  c.clear();
  EXPECT_NE(parse_crack_text("circle 1 2 3\n", c).find("unknown crack kind"), std::string::npos);
  c.clear();
  EXPECT_NE(parse_crack_text("segment 0 0 nan 0 -1 1\n", c).find("finite"), std::string::npos);
  c.clear();
  EXPECT_NE(parse_crack_text("plane 0 0 0 0 0 1 0 0 1 1 1\n", c).find("perpendicular"), std::string::npos);
}

TEST(CrackFile, RoundTripIsExact)
{
  std::vector<CrackRect> c;
  ASSERT_EQ(parse_crack_text("segment 0.1 0.2 0.30000000000000004 0.7 -1e-3 2e-3\n"
                             "plane 1 2 3 0.3 0.4 0.5 0.5 0 -0.3 0.25 0.125\n", c), "");
  std::string again;
  for (const auto &k : c) again += format_crack(k) + "\n";
  std::vector<CrackRect> d;
  ASSERT_EQ(parse_crack_text(again, d), "");
  ASSERT_EQ(d.size(), 2u);
  for (int k = 0; k < 6; k++) EXPECT_EQ(c[0].seg()[k], d[0].seg()[k]);
  EXPECT_EQ(c[1].n.x, d[1].n.x);
  EXPECT_EQ(c[1].u.z, d[1].u.z);
  EXPECT_EQ(c[1].hu, d[1].hu);
}

TEST(CrackFile, BinaryTextIsRefusedWithItsOffset)
{
  std::vector<CrackRect> got;
  const std::string text = std::string("segment 1 1 2 2 0 1\n") + '\0' + "x";
  EXPECT_EQ(parse_crack_text(text, got), "is not a text file (control byte 0 at offset 20)");
  got.clear();
  EXPECT_EQ(parse_crack_text("segment 1 1 2 2 0 1\r\n\tsegment 1 1 3 3 0 1\n", got), "");
  EXPECT_EQ(got.size(), 2u);
}
