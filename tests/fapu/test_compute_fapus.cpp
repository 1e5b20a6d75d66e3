// compute_fapus (spec §2): exact values on a synthetic face, one error per missing point,
// and a mirrored face rejected.
#include <gtest/gtest.h>

#include <string>

#include "m4face/fapu/fapu.h"

namespace m4face::fapu {
namespace {

void put(FeaturePointSet& s, const char* name, double x, double y, double z = 0) {
  s[static_cast<size_t>(*feature_point_index(name))] = Point3{x, y, z};
}

// Integer coordinates so that every FAPU is an exact binary fraction.
FeaturePointSet synthetic_face() {
  FeaturePointSet s;
  put(s, "3.1", 30, 45);   // left eye: upper lid
  put(s, "3.3", 30, 35);   // left eye: lower lid -> 10
  put(s, "3.2", -34, 48);  // right eye: upper lid
  put(s, "3.4", -34, 36);  // right eye: lower lid -> 12
  put(s, "3.5", 30, 35);   // left pupil
  put(s, "3.6", -34, 37);  // right pupil: ES0 = 64, mean y = 36
  put(s, "9.15", 0, 0);    // ENS0 = 36
  put(s, "2.2", 0, -20);   // MNS0 = 20
  put(s, "8.3", 25, -22);  // MW0 = 50
  put(s, "8.4", -25, -22);
  return s;
}

TEST(ComputeFapus, SyntheticFaceGivesExactUnits) {
  auto r = compute_fapus(synthetic_face());
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->irisd, 11.0 / 1024);  // mean of 10 and 12
  EXPECT_EQ(r->es, 64.0 / 1024);
  EXPECT_EQ(r->ens, 36.0 / 1024);
  EXPECT_EQ(r->mns, 20.0 / 1024);
  EXPECT_EQ(r->mw, 50.0 / 1024);
  EXPECT_EQ(r->au, 1e-5);
  EXPECT_EQ(r->get(Unit::kIRISD), r->irisd);
  EXPECT_EQ(r->get(Unit::kES), r->es);
  EXPECT_EQ(r->get(Unit::kENS), r->ens);
  EXPECT_EQ(r->get(Unit::kMNS), r->mns);
  EXPECT_EQ(r->get(Unit::kMW), r->mw);
  EXPECT_EQ(r->get(Unit::kAU), 1e-5);
  EXPECT_EQ(r->get(Unit::kNone), 0);
}

TEST(ComputeFapus, OneEyeIsEnoughForIrisd) {
  FeaturePointSet left = synthetic_face();
  left[static_cast<size_t>(*feature_point_index("3.2"))].reset();
  auto r = compute_fapus(left);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->irisd, 10.0 / 1024);

  FeaturePointSet right = synthetic_face();
  right[static_cast<size_t>(*feature_point_index("3.3"))].reset();
  r = compute_fapus(right);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->irisd, 12.0 / 1024);
}

TEST(ComputeFapus, EachMissingPointIsNamed) {
  for (const char* name : {"3.5", "3.6", "9.15", "2.2", "8.3", "8.4"}) {
    FeaturePointSet s = synthetic_face();
    s[static_cast<size_t>(*feature_point_index(name))].reset();
    auto r = compute_fapus(s);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_EQ(r.error().kind, ErrorKind::kMissing) << name;
    EXPECT_NE(r.error().message.find(std::string("feature point ") + name + " "), std::string::npos)
        << r.error().message;
  }
  // Both eyes lose a lid: IRISD0 cannot be measured, and the first missing lid is named.
  FeaturePointSet s = synthetic_face();
  s[static_cast<size_t>(*feature_point_index("3.1"))].reset();
  s[static_cast<size_t>(*feature_point_index("3.4"))].reset();
  auto r = compute_fapus(s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kMissing);
  EXPECT_NE(r.error().message.find("feature point 3.1 "), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("IRISD0"), std::string::npos) << r.error().message;

  auto none = compute_fapus(FeaturePointSet{});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().kind, ErrorKind::kMissing);
}

TEST(ComputeFapus, MirroredFaceIsInvalid) {
  FeaturePointSet s = synthetic_face();
  for (auto& p : s)
    if (p) p->x = -p->x;
  auto r = compute_fapus(s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(r.error().message.find("ES0"), std::string::npos) << r.error().message;
}

TEST(ComputeFapus, UpsideDownFaceIsInvalid) {
  FeaturePointSet s = synthetic_face();
  for (auto& p : s)
    if (p) p->y = -p->y;
  auto r = compute_fapus(s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(r.error().message.find("IRISD0"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace m4face::fapu
