#include "m4face/face/regions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

#include "m4face/face/procedural_head.h"

namespace m4face::face {
namespace {

Region region_of(const FaceModel& f, const char* fp) {
  return f.vertex_region[static_cast<size_t>(f.feature_point(fp)->vertex)];
}

TEST(Regions, NamesRoundTrip) {
  for (int i = 0; i < kNumRegions; ++i) {
    const auto r = static_cast<Region>(i);
    EXPECT_EQ(region_from_name(region_name(r)), r);
  }
  EXPECT_FALSE(region_from_name("chin").has_value());
}

TEST(Regions, EveryRegionIsUsedOnTheProceduralHead) {
  const FaceModel f = make_procedural_head();
  std::array<int, kNumRegions> count{};
  for (Region r : f.vertex_region) ++count[static_cast<size_t>(r)];
  for (int i = 0; i < kNumRegions; ++i)
    EXPECT_GT(count[static_cast<size_t>(i)], 0) << region_name(static_cast<Region>(i));
}

TEST(Regions, FeaturePointsFallInTheirRegion) {
  const FaceModel f = make_procedural_head();
  const std::pair<const char*, Region> expect[] = {
      {"3.5", Region::kEyeballLeft}, {"3.6", Region::kEyeballRight}, {"3.1", Region::kEyelidLeft},
      {"3.3", Region::kEyelidLeft},  {"3.2", Region::kEyelidRight},  {"3.13", Region::kEyelidLeft},
      {"3.7", Region::kEyelidLeft},  {"3.12", Region::kEyelidRight}, {"4.3", Region::kForehead},
      {"4.1", Region::kForehead},    {"4.6", Region::kForehead},     {"9.3", Region::kNose},
      {"9.1", Region::kNose},        {"9.12", Region::kNose},        {"2.2", Region::kUpperMouth},
      {"2.6", Region::kUpperMouth},  {"8.1", Region::kUpperMouth},   {"8.10", Region::kUpperMouth},
      {"2.3", Region::kLowerMouth},  {"2.8", Region::kLowerMouth},   {"8.2", Region::kLowerMouth},
      {"2.10", Region::kLowerMouth}, {"2.1", Region::kLowerMouth},   {"2.11", Region::kLowerMouth},
      {"5.1", Region::kCheekLeft},   {"5.2", Region::kCheekRight},   {"5.3", Region::kCheekLeft},
      {"9.8", Region::kTeethUpper},  {"9.9", Region::kTeethLower},   {"6.1", Region::kTongue},
      {"10.1", Region::kEars},       {"10.4", Region::kEars},        {"11.6", Region::kRemainder},
      {"11.4", Region::kRemainder},
  };
  for (const auto& [fp, r] : expect) EXPECT_EQ(region_name(region_of(f, fp)), region_name(r)) << fp;
}

TEST(Regions, OverridesApplyInOrder) {
  FaceModel f = make_procedural_head();
  const RegionOverride o[] = {{5, Region::kNose}, {7, Region::kTongue}, {5, Region::kEars}};
  ASSERT_TRUE(compute_regions(f, o).ok());
  EXPECT_EQ(f.vertex_region[5], Region::kEars);
  EXPECT_EQ(f.vertex_region[7], Region::kTongue);
}

TEST(Regions, OverrideOutOfRangeIsAnErrorAndChangesNothing) {
  FaceModel f = make_procedural_head();
  const auto before = f.vertex_region;
  const RegionOverride o[] = {{5, Region::kNose},
                              {static_cast<uint32_t>(f.vertex_count()), Region::kNose}};
  const Status st = compute_regions(f, o);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::kOutOfRange);
  EXPECT_NE(st.error().message.find(std::to_string(f.vertex_count())), std::string::npos);
  EXPECT_EQ(f.vertex_region, before);
}

TEST(Regions, MissingFeaturePointIsNamed) {
  FaceModel f = make_procedural_head();
  f.source = "face.json";
  f.feature_points[*fapu::feature_point_index("9.15")].present = false;
  const Status st = compute_regions(f);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::kMissing);
  EXPECT_EQ(st.error().where.item, "9.15");
  EXPECT_EQ(st.error().where.file, "face.json");
}

TEST(Regions, EarsAreOptional) {
  FaceModel f = make_procedural_head();
  for (const char* n :
       {"10.1", "10.2", "10.3", "10.4", "10.5", "10.6", "10.7", "10.8", "10.9", "10.10"})
    f.feature_points[*fapu::feature_point_index(n)].present = false;
  ASSERT_TRUE(compute_regions(f).ok());
  for (Region r : f.vertex_region) EXPECT_NE(r, Region::kEars);
}

// Regions are computed from the points, not from a fixed size: a head scaled to metres
// and moved gets the same assignment.
TEST(Regions, InvariantUnderScaleAndTranslation) {
  const FaceModel a = make_procedural_head();
  FaceModel b = a;
  for (size_t i = 0; i < b.positions.size(); ++i)
    b.positions[i] = static_cast<float>(b.positions[i] * 0.001 + (i % 3 == 1 ? 1.5 : 0.0));
  for (FeaturePoint& fp : b.feature_points) {
    fp.position.x *= 0.001;
    fp.position.y = fp.position.y * 0.001 + 1.5;
    fp.position.z *= 0.001;
  }
  ASSERT_TRUE(compute_regions(b).ok());
  size_t differ = 0;
  for (size_t v = 0; v < a.vertex_count(); ++v) differ += a.vertex_region[v] != b.vertex_region[v];
  EXPECT_LE(differ, a.vertex_count() / 200);
}

// Overlapping rows (issue 15): an upper-lip vertex inside the mouth that lies below a
// lower-lip vertex it shares a triangle with turns that triangle over as soon as the lower
// lip drops, so it goes to the lower lip. A face built to break it: the procedural head
// with one such vertex pushed below its lower-lip neighbour.
TEST(Regions, AnUpperLipVertexUnderTheLowerLipInsideTheMouthGoesToTheLowerLip) {
  FaceModel f = make_procedural_head();
  double inside_z = 1e30;
  for (const char* c : {"2.4", "2.5", "8.3", "8.4"})
    inside_z = std::min(inside_z, static_cast<double>(f.feature_point(c)->position.z));
  std::vector<bool> feature(f.vertex_count(), false);
  for (const FeaturePoint& fp : f.feature_points)
    if (fp.present && fp.vertex >= 0) feature[static_cast<size_t>(fp.vertex)] = true;
  // An upper-lip vertex behind the corners with a lower-lip neighbour above which it can go.
  int upper = -1, lower = -1;
  for (size_t t = 0; t < f.triangle_count() && upper < 0; ++t) {
    for (int i = 0; i < 3 && upper < 0; ++i) {
      const uint32_t u = f.triangles[3 * t + i], l = f.triangles[3 * t + (i + 1) % 3];
      if (f.vertex_region[u] == Region::kUpperMouth && f.vertex_region[l] == Region::kLowerMouth &&
          !feature[u] && f.positions[3 * u + 2] < inside_z) {
        upper = static_cast<int>(u);
        lower = static_cast<int>(l);
      }
    }
  }
  ASSERT_GE(upper, 0) << "no upper-lip vertex inside the mouth next to the lower lip";
  const size_t u = static_cast<size_t>(upper), l = static_cast<size_t>(lower);
  ASSERT_TRUE(compute_regions(f).ok());
  EXPECT_EQ(region_name(f.vertex_region[u]), region_name(Region::kUpperMouth))
      << "as made, vertex " << u << " is upper lip";
  f.positions[3 * u + 1] = f.positions[3 * l + 1] - 0.5f;  // 0.5 mm under its neighbour
  ASSERT_TRUE(compute_regions(f).ok());
  EXPECT_EQ(region_name(f.vertex_region[u]), region_name(Region::kLowerMouth));
  // And nowhere inside the mouth does an upper-lip vertex stay under the lower lip.
  for (size_t t = 0; t < f.triangle_count(); ++t) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = f.triangles[3 * t + i];
      if (f.vertex_region[a] != Region::kUpperMouth || feature[a] ||
          f.positions[3 * a + 2] >= inside_z)
        continue;
      for (int j = 1; j < 3; ++j) {
        const uint32_t b = f.triangles[3 * t + (i + j) % 3];
        if (f.vertex_region[b] == Region::kLowerMouth) {
          EXPECT_LE(f.positions[3 * b + 1], f.positions[3 * a + 1])
              << "upper-lip vertex " << a << " under lower-lip vertex " << b;
        }
      }
    }
  }
}

}  // namespace
}  // namespace m4face::face
