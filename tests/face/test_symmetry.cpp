#include "m4face/face/symmetry.h"

#include <gtest/gtest.h>

#include "m4face/fapu/tables.h"

namespace m4face::face {
namespace {

TEST(Symmetry, MirrorIsAnInvolutionOverAll84) {
  int midline = 0;
  for (const auto& fp : fapu::feature_points()) {
    const std::string_view m = mirror_feature_point(fp.name);
    ASSERT_FALSE(m.empty()) << fp.name;
    EXPECT_EQ(mirror_feature_point(m), fp.name);
    EXPECT_EQ(fp.group, fapu::feature_points()[*fapu::feature_point_index(m)].group) << fp.name;
    if (is_midline_feature_point(fp.name)) ++midline;
  }
  EXPECT_EQ(midline, 20);
}

TEST(Symmetry, KnownPairs) {
  EXPECT_EQ(mirror_feature_point("3.7"), "3.12");
  EXPECT_EQ(mirror_feature_point("3.11"), "3.8");
  EXPECT_EQ(mirror_feature_point("8.10"), "8.9");
  EXPECT_EQ(mirror_feature_point("11.2"), "11.3");
  EXPECT_EQ(mirror_feature_point("2.1"), "2.1");
  EXPECT_TRUE(is_midline_feature_point("9.15"));
  EXPECT_FALSE(is_midline_feature_point("9.1"));
  EXPECT_EQ(mirror_feature_point("12.1"), "");
  EXPECT_FALSE(is_midline_feature_point("x"));
}

}  // namespace
}  // namespace m4face::face
