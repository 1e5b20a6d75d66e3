#include "m4face/face/procedural_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "face_checks.h"
#include "m4face/face/geometry.h"
#include "m4face/face/symmetry.h"

namespace m4face::face {
namespace {

const FaceModel& head() {
  static const FaceModel h = make_procedural_head();
  return h;
}

TEST(ProceduralHead, WellFormedAndSmall) {
  testing::expect_well_formed(head());
  EXPECT_GE(head().vertex_count(), 300u);
  EXPECT_LE(head().vertex_count(), 2600u);
  EXPECT_EQ(head().unit_mm, 1.0);
}

TEST(ProceduralHead, PartsInOrder) {
  const char* names[] = {"skin",        "eye_left", "eye_right", "teeth_upper",
                         "teeth_lower", "tongue",   "mouth"};
  const PartKind kinds[] = {PartKind::kSkin,       PartKind::kEyeLeft,    PartKind::kEyeRight,
                            PartKind::kTeethUpper, PartKind::kTeethLower, PartKind::kTongue,
                            PartKind::kOther};
  ASSERT_EQ(head().parts.size(), std::size(names));
  for (size_t i = 0; i < std::size(names); ++i) {
    EXPECT_EQ(head().parts[i].name, names[i]);
    EXPECT_EQ(head().parts[i].kind, kinds[i]);
    EXPECT_GT(head().parts[i].triangle_count, 0u) << names[i];
    EXPECT_EQ(head().find_part(kinds[i]), static_cast<int>(i));
  }
}

TEST(ProceduralHead, All84FeaturePointsPresentAndOnTheirVertex) {
  for (size_t i = 0; i < head().feature_points.size(); ++i) {
    const FeaturePoint& fp = head().feature_points[i];
    const std::string_view name = fapu::feature_points()[i].name;
    ASSERT_TRUE(fp.present) << name;
    if (name == "7.1" || name == "11.5") {
      EXPECT_EQ(fp.vertex, -1) << name;
      continue;
    }
    ASSERT_GE(fp.vertex, 0) << name;
    ASSERT_LT(static_cast<size_t>(fp.vertex), head().vertex_count()) << name;
    const float* p = &head().positions[3 * static_cast<size_t>(fp.vertex)];
    EXPECT_EQ(fp.position.x, p[0]) << name;
    EXPECT_EQ(fp.position.y, p[1]) << name;
    EXPECT_EQ(fp.position.z, p[2]) << name;
  }
}

TEST(ProceduralHead, FeaturePointsOnTheRightPart) {
  const auto part_of = [](const char* n) {
    return head()
        .parts[head().vertex_part[static_cast<size_t>(head().feature_point(n)->vertex)]]
        .kind;
  };
  EXPECT_EQ(part_of("3.5"), PartKind::kEyeLeft);
  EXPECT_EQ(part_of("3.6"), PartKind::kEyeRight);
  EXPECT_EQ(part_of("9.8"), PartKind::kTeethUpper);
  EXPECT_EQ(part_of("9.10"), PartKind::kTeethUpper);
  EXPECT_EQ(part_of("9.9"), PartKind::kTeethLower);
  EXPECT_EQ(part_of("9.11"), PartKind::kTeethLower);
  for (const char* n : {"6.1", "6.2", "6.3", "6.4"}) EXPECT_EQ(part_of(n), PartKind::kTongue) << n;
  for (const char* n : {"2.1", "2.2", "3.1", "4.1", "8.1", "9.3", "10.1", "11.4"})
    EXPECT_EQ(part_of(n), PartKind::kSkin) << n;
}

TEST(ProceduralHead, FapusAreHuman) {
  const fapu::Fapus& u = head().fapus;
  EXPECT_GT(u.irisd * 1024, 8);
  EXPECT_LT(u.irisd * 1024, 14);
  EXPECT_GT(u.es * 1024, 50);
  EXPECT_LT(u.es * 1024, 70);
  EXPECT_GT(u.ens * 1024, 35);
  EXPECT_LT(u.ens * 1024, 55);
  EXPECT_GT(u.mns * 1024, 12);
  EXPECT_LT(u.mns * 1024, 25);
  EXPECT_GT(u.mw * 1024, 40);
  EXPECT_LT(u.mw * 1024, 60);
  EXPECT_DOUBLE_EQ(u.au, 1e-5);
}

TEST(ProceduralHead, MidlineAndMirrorSymmetry) {
  for (const auto& info : fapu::feature_points()) {
    const fapu::Point3& p = head().feature_point(info.name)->position;
    if (is_midline_feature_point(info.name)) {
      EXPECT_LT(std::abs(p.x), 1e-3) << info.name;
    } else {
      const fapu::Point3& q = head().feature_point(mirror_feature_point(info.name))->position;
      EXPECT_NEAR(p.x, -q.x, 1e-3) << info.name;
      EXPECT_NEAR(p.y, q.y, 1e-3) << info.name;
      EXPECT_NEAR(p.z, q.z, 1e-3) << info.name;
    }
  }
}

TEST(ProceduralHead, LeftIsPlusXAndAnatomyInOrder) {
  const auto P = [](const char* n) { return head().feature_point(n)->position; };
  EXPECT_GT(P("3.5").x, 0);
  EXPECT_LT(P("3.6").x, 0);
  EXPECT_GT(P("3.7").x, P("3.11").x);  // the left eye's left corner is its outer one
  EXPECT_GT(P("11.4").y, P("11.1").y);
  EXPECT_GT(P("11.1").y, P("4.3").y);
  EXPECT_GT(P("4.3").y, P("3.1").y);
  EXPECT_GT(P("3.1").y, P("3.3").y);
  EXPECT_GT(P("3.3").y, P("9.3").y);
  EXPECT_GT(P("9.3").z, P("9.15").z);  // the nose tip sticks out
  EXPECT_GT(P("9.15").y, P("8.1").y);
  EXPECT_GT(P("8.1").y, P("2.2").y);
  EXPECT_GT(P("2.2").y, P("2.3").y);
  EXPECT_GT(P("2.3").y, P("8.2").y);
  EXPECT_GT(P("8.2").y, P("2.10").y);
  EXPECT_GT(P("2.10").y, P("2.1").y);
  EXPECT_GT(P("9.8").y, P("9.10").y);
  EXPECT_GT(P("9.10").y, P("9.11").y);
  EXPECT_GT(P("9.11").y, P("9.9").y);
  EXPECT_GT(P("8.3").x, P("2.4").x);
  EXPECT_GT(P("2.4").x, P("2.6").x);
  EXPECT_GT(P("2.6").x, P("2.2").x - 1e-9);
  EXPECT_GT(P("10.1").y, P("10.5").y);
  EXPECT_LT(P("11.6").z, P("7.1").z);
  EXPECT_LT(P("6.1").z, P("9.11").z);  // the tongue is behind the lower teeth
}

// The lips are separate: no triangle joins the upper inner lip line to the lower one, so
// the mouth can open.
TEST(ProceduralHead, MouthAndEyesAreOpenSlits) {
  const auto connected = [](const char* a, const char* b) {
    const auto va = static_cast<uint32_t>(head().feature_point(a)->vertex);
    const auto vb = static_cast<uint32_t>(head().feature_point(b)->vertex);
    for (size_t t = 0; t < head().triangle_count(); ++t) {
      std::set<uint32_t> tri(head().triangles.begin() + 3 * t,
                             head().triangles.begin() + 3 * t + 3);
      if (tri.count(va) && tri.count(vb)) return true;
    }
    return false;
  };
  EXPECT_NE(head().feature_point("2.2")->vertex, head().feature_point("2.3")->vertex);
  EXPECT_FALSE(connected("2.2", "2.3"));
  EXPECT_FALSE(connected("2.6", "2.8"));
  EXPECT_FALSE(connected("3.1", "3.3"));
  EXPECT_FALSE(connected("3.2", "3.4"));
  EXPECT_GT(head().feature_point("2.2")->position.y - head().feature_point("2.3")->position.y, 0.5);
}

TEST(ProceduralHead, NormalsAreUnitAndFaceOutOnTheFace) {
  for (size_t v = 0; v < head().vertex_count(); ++v) {
    const float* n = &head().normals[3 * v];
    ASSERT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-4) << v;
  }
  for (const char* fp : {"9.3", "2.10", "4.3", "11.1", "3.5"})
    EXPECT_GT(head().normals[3 * static_cast<size_t>(head().feature_point(fp)->vertex) + 2], 0.3f)
        << fp;
  EXPECT_LT(head().normals[3 * static_cast<size_t>(head().feature_point("11.6")->vertex) + 2],
            -0.5f);
}

TEST(ProceduralHead, Deterministic) {
  const FaceModel a = make_procedural_head();
  EXPECT_EQ(a.positions, head().positions);
  EXPECT_EQ(a.triangles, head().triangles);
  EXPECT_EQ(a.vertex_region, head().vertex_region);
}

TEST(FaceModel, Helpers) {
  EXPECT_EQ(part_kind_name(PartKind::kTeethLower), "teeth_lower");
  EXPECT_EQ(part_kind_name(PartKind::kOther), "other");
  EXPECT_EQ(region_name(Region::kEyelidLeft), "eyelid_left");
  EXPECT_EQ(region_name(Region::kLowerMouth), "lower_mouth");
  EXPECT_EQ(head().feature_point("99.1"), nullptr);
  EXPECT_EQ(head().feature_point(""), nullptr);
  ASSERT_NE(head().feature_point("10.10"), nullptr);
  EXPECT_EQ(head().feature_point("10.10"),
            &head().feature_points[*fapu::feature_point_index("10.10")]);
  FaceModel empty;
  EXPECT_EQ(empty.find_part(PartKind::kSkin), -1);
}

}  // namespace
}  // namespace m4face::face
