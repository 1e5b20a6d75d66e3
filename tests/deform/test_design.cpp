// The control-point design: computed from the feature points, and overridable.
#include <gtest/gtest.h>

#include <string_view>

#include <cmath>
#include <set>

#include "design_internal.h"
#include "m4face/fapu/tables.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

TEST(Design, EveryTranslatedFeaturePointIsAnActiveDirectPoint) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  for (const fapu::FapInfo& fap : fapu::fap_table()) {
    if (fap.motion != fapu::Motion::kTranslate || fap.feature_point.empty()) continue;
    const int fp = *fapu::feature_point_index(fap.feature_point);
    const face::FeaturePoint& p = f.feature_points[static_cast<size_t>(fp)];
    ASSERT_TRUE(p.present);
    if (!is_dffd_region(f.vertex_region[static_cast<size_t>(p.vertex)])) continue;
    const int c = d.find_active_feature_point(fp);
    ASSERT_GE(c, 0) << fap.name << " " << fap.feature_point;
    const ControlPoint& cp = d.points[static_cast<size_t>(c)];
    EXPECT_EQ(cp.vertex, p.vertex) << cp.name;
    EXPECT_EQ(cp.region, f.vertex_region[static_cast<size_t>(p.vertex)]) << cp.name;
    EXPECT_EQ(cp.name, fap.feature_point);
  }
}

TEST(Design, HasEveryKindOfPoint) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  std::set<std::string> names;
  int count[4] = {};
  int direct = 0, indirect = 0;
  for (const ControlPoint& cp : d.points) {
    EXPECT_TRUE(names.insert(cp.name).second) << "duplicate " << cp.name;
    ++count[static_cast<int>(cp.role)];
    EXPECT_GT(cp.weight, 0);
    if (cp.vertex >= 0) {
      ++direct;
      for (size_t k = 0; k < 3; ++k)
        EXPECT_EQ(cp.position[k], f.positions[3 * static_cast<size_t>(cp.vertex) + k]);
      EXPECT_EQ(f.vertex_region[static_cast<size_t>(cp.vertex)], cp.region) << cp.name;
    } else {
      ++indirect;
    }
    if (cp.role == CpRole::kPassive) {
      EXPECT_NE(cp.driver, cp.region) << cp.name;
      EXPECT_TRUE(is_dffd_region(cp.driver)) << cp.name;
    }
  }
  EXPECT_GE(count[static_cast<int>(CpRole::kActive)], 40);
  EXPECT_GE(count[static_cast<int>(CpRole::kDependent)], 12);
  EXPECT_GE(count[static_cast<int>(CpRole::kBorder)], 10);
  EXPECT_GE(count[static_cast<int>(CpRole::kPassive)], 6);
  EXPECT_GT(direct, 3 * indirect) << "most points are direct";
  EXPECT_GE(indirect, 1);
}

// Motion crosses region borders only where the design says: the lower lip holds the lip
// corners (passive points on the upper lip's corner points), nothing drives the
// remainder, the lips never drive each other both ways, and the region order is a chain
// (the deformer accepts the design).
TEST(Design, PassivePointsJoinTheLipCornersAndNeverReachTheRemainder) {
  const ControlPointDesign& d = test::procedural_design();
  for (const char* corner : {"2.4", "2.5", "8.3", "8.4"}) {
    const ControlPoint& key = d.points[static_cast<size_t>(d.find(corner))];
    bool held = false;
    for (const ControlPoint& cp : d.points) {
      if (cp.role != CpRole::kPassive || cp.region != face::Region::kLowerMouth) continue;
      held = held || (cp.driver == key.region && cp.vertex < 0 && cp.position == key.position);
    }
    EXPECT_TRUE(held) << corner;
  }
  for (const ControlPoint& cp : d.points) {
    if (cp.role != CpRole::kPassive) continue;
    EXPECT_NE(cp.region, face::Region::kRemainder) << cp.name;
    EXPECT_FALSE(cp.region == face::Region::kUpperMouth && cp.driver == face::Region::kLowerMouth)
        << cp.name;
  }
  EXPECT_NE(test::make_deformer(test::procedural_head(), d), nullptr);
}

// A driven region's edge along its driver is a seam of passive points on its own
// vertices, each on a triangle it shares with the driver.
TEST(Design, SeamsLieOnTheBorderWithTheirDriver) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  int seams = 0;
  for (const ControlPoint& cp : d.points) {
    if (cp.name.rfind("seam.", 0) != 0) continue;
    ++seams;
    ASSERT_EQ(cp.role, CpRole::kPassive) << cp.name;
    ASSERT_GE(cp.vertex, 0) << cp.name;
    bool touches = false;
    for (size_t t = 0; t < f.triangle_count() && !touches; ++t) {
      const uint32_t* tri = &f.triangles[3 * t];
      if (tri[0] != static_cast<uint32_t>(cp.vertex) &&
          tri[1] != static_cast<uint32_t>(cp.vertex) &&
          tri[2] != static_cast<uint32_t>(cp.vertex)) {
        continue;
      }
      for (int i = 0; i < 3; ++i) touches = touches || f.vertex_region[tri[i]] == cp.driver;
    }
    EXPECT_TRUE(touches) << cp.name;
  }
  EXPECT_GT(seams, 10);
}

// Dependent points are the lip lines' and the brow lines' (brow.*, in the forehead, where
// the procedural head's brow points lie).
TEST(Design, DependentLipPointsBlendTheirKeys) {
  const ControlPointDesign& d = test::procedural_design();
  int dependents = 0;
  for (const ControlPoint& cp : d.points) {
    if (cp.role != CpRole::kDependent) continue;
    ++dependents;
    double sum = 0;
    for (size_t j = 0; j < 4; ++j) {
      if (cp.bezier_keys[j] < 0) continue;
      EXPECT_EQ(d.points[static_cast<size_t>(cp.bezier_keys[j])].role, CpRole::kActive);
      sum += cp.bezier_weights[j];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12) << cp.name;
    if (cp.name.starts_with("brow.")) {
      EXPECT_EQ(cp.region, face::Region::kForehead) << cp.name;
      continue;
    }
    EXPECT_TRUE(cp.region == face::Region::kUpperMouth || cp.region == face::Region::kLowerMouth)
        << cp.name;
  }
  EXPECT_GE(dependents, 12);
  EXPECT_GE(d.find("8.9"), 0) << "Cupid's bow points are dependents of the outer upper lip";
}

// Each brow line (4.1-4.3-4.5, 4.2-4.4-4.6) has a dependent point between consecutive keys,
// on a skin vertex of the forehead, blending the brow's own points only.
TEST(Design, DependentBrowPointsBlendTheBrowsPoints) {
  const ControlPointDesign& d = test::procedural_design();
  const face::FaceModel& f = test::procedural_head();
  // The outer segments' points (4.3-4.5 and mirror) are there; an inner one (4.1-4.3) may
  // be left out, where it would lie in the sweep of squeeze_*_eyebrow (control_points.cpp,
  // add_brow_lines), as on this head.
  for (const char* name : {"brow.4.1.1", "brow.4.1.2", "brow.4.2.1", "brow.4.2.2"}) {
    const int i = d.find(name);
    if (std::string_view(name).ends_with(".1") && i < 0) continue;
    ASSERT_GE(i, 0) << name;
    const ControlPoint& cp = d.points[static_cast<size_t>(i)];
    EXPECT_EQ(cp.role, CpRole::kDependent) << name;
    EXPECT_EQ(cp.region, face::Region::kForehead) << name;
    ASSERT_GE(cp.vertex, 0) << name;
    EXPECT_EQ(f.parts[f.vertex_part[static_cast<size_t>(cp.vertex)]].kind, face::PartKind::kSkin)
        << name;
    for (size_t j = 0; j < 4; ++j) {
      if (cp.bezier_keys[j] < 0) continue;
      EXPECT_TRUE(d.points[static_cast<size_t>(cp.bezier_keys[j])].name.starts_with("4.")) << name;
    }
  }
}

TEST(Design, CatmullRomWeights) {
  const auto w = catmull_rom_weights(0.5);
  EXPECT_DOUBLE_EQ(w[0], -1.0 / 16);
  EXPECT_DOUBLE_EQ(w[1], 9.0 / 16);
  EXPECT_DOUBLE_EQ(w[2], 9.0 / 16);
  EXPECT_DOUBLE_EQ(w[3], -1.0 / 16);
  const auto w0 = catmull_rom_weights(0);
  EXPECT_EQ(w0[1], 1.0);
  EXPECT_EQ(w0[0] + w0[2] + w0[3], 0.0);
}

TEST(Design, IsDeterministic) {
  auto again = design_control_points(test::procedural_head());
  ASSERT_TRUE(again.ok());
  const ControlPointDesign& d = test::procedural_design();
  ASSERT_EQ(again->points.size(), d.points.size());
  for (size_t i = 0; i < d.points.size(); ++i) {
    EXPECT_EQ(again->points[i].name, d.points[i].name);
    EXPECT_EQ(again->points[i].vertex, d.points[i].vertex);
  }
}

TEST(Design, RoleNames) {
  EXPECT_EQ(role_name(CpRole::kActive), "active");
  EXPECT_EQ(role_name(CpRole::kDependent), "dependent");
  EXPECT_EQ(role_name(CpRole::kBorder), "border");
  EXPECT_EQ(role_name(CpRole::kPassive), "passive");
}

Result<ControlPointDesign> with_overrides(const std::string& json) {
  face::FaceModel f = test::procedural_head();
  f.control_point_overrides = json;
  return design_control_points(f);
}

TEST(Overrides, ChangeRemoveAndAdd) {
  const ControlPointDesign& base = test::procedural_design();
  const int corner = base.find("8.3");
  ASSERT_GE(corner, 0);
  auto d = with_overrides(R"([
    {"name": "2.2", "weight": 2.5},
    {"name": "8.3", "remove": true},
    {"name": "extra.border", "region": "cheek_left", "role": "border", "vertex": 5},
    {"name": "extra.passive", "region": "cheek_left", "role": "passive", "driver": "upper_mouth",
     "position": [1, 2, 3], "weight": 0.5}
  ])");
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  EXPECT_EQ(d->points[static_cast<size_t>(d->find("2.2"))].weight, 2.5);
  EXPECT_LT(d->find("8.3"), 0);
  // The outer lip lines' dependents lost a key and went with it.
  for (const ControlPoint& cp : d->points) {
    for (int32_t k : cp.bezier_keys) {
      if (k >= 0) {
        EXPECT_EQ(d->points[static_cast<size_t>(k)].role, CpRole::kActive);
      }
    }
    EXPECT_NE(cp.name, "lip.outer_upper.4");
  }
  const ControlPoint& b = d->points[static_cast<size_t>(d->find("extra.border"))];
  EXPECT_EQ(b.role, CpRole::kBorder);
  EXPECT_EQ(b.region, face::Region::kCheekLeft);
  EXPECT_EQ(b.position[0], test::procedural_head().positions[15]);
  const ControlPoint& p = d->points[static_cast<size_t>(d->find("extra.passive"))];
  EXPECT_EQ(p.driver, face::Region::kUpperMouth);
  EXPECT_EQ(p.vertex, -1);
  EXPECT_EQ(p.position[2], 3.0);
  EXPECT_TRUE(Deformer::create(test::procedural_head(), d.value()).ok());
}

TEST(Overrides, Errors) {
  struct Case {
    const char* json;
    ErrorKind kind;
    const char* item;
  };
  const Case cases[] = {
      {"[{\"name\": \"2.2\", \"weight\": 0}]", ErrorKind::kOutOfRange, "2.2"},
      {"[{\"name\": \"2.2\", \"colour\": 1}]", ErrorKind::kSyntax, "2.2"},
      {"[{\"name\": \"new\", \"vertex\": 1}]", ErrorKind::kMissing, "new"},
      {"[{\"name\": \"new\", \"region\": \"nowhere\", \"role\": \"border\", \"vertex\": 1}]",
       ErrorKind::kInvalid, "new"},
      {"[{\"name\": \"new\", \"region\": \"eyeball_left\", \"role\": \"border\", \"vertex\": 1}]",
       ErrorKind::kInvalid, "new"},
      {"[{\"name\": \"new\", \"region\": \"nose\", \"role\": \"border\", \"vertex\": 99999999}]",
       ErrorKind::kOutOfRange, "new"},
      {"[{\"name\": \"new\", \"region\": \"nose\", \"role\": \"passive\", \"vertex\": 1}]",
       ErrorKind::kInvalid, "new"},
      {"[{\"name\": \"new\", \"region\": \"nose\", \"role\": \"border\", \"position\": [1, 2]}]",
       ErrorKind::kSyntax, "new"},
      {"[{\"name\": \"gone\", \"remove\": true}]", ErrorKind::kMissing, "gone"},
      {"[{\"weight\": 1}]", ErrorKind::kSyntax, "item 0"},
      {"{\"name\": \"2.2\"}", ErrorKind::kSyntax, ""},
  };
  for (const Case& c : cases) {
    auto d = with_overrides(c.json);
    ASSERT_FALSE(d.ok()) << c.json;
    EXPECT_EQ(d.error().kind, c.kind) << c.json << ": " << d.error().to_string();
    EXPECT_EQ(d.error().where.item, c.item) << c.json;
  }
  auto bad = with_overrides("[{\"name\": \"2.2\",, }]");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, ErrorKind::kSyntax);
  EXPECT_EQ(bad.error().where.bit / 8, 17);
  EXPECT_TRUE(with_overrides("  \n").ok());
}

}  // namespace
}  // namespace m4face::deform
