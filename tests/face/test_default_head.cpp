// The default head (built from human.zae by tools/headgen) and its feature-point table.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "face_checks.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/symmetry.h"

namespace m4face::face {
namespace {

const FaceModel* default_head() {
  static const Result<FaceModel> f = [] {
    LoadOptions o;
    return load_default_face(o);
  }();
  return f.ok() ? &f.value() : nullptr;
}

#define REQUIRE_DEFAULT_HEAD()                                                              \
  if (!default_head()) {                                                                    \
    GTEST_SKIP()                                                                            \
        << "default head not built (needs /usr/share/assimp/models/Collada/human.zae from " \
           "assimp-testmodels): "                                                           \
        << load_default_face().error().to_string();                                         \
  }

double mm(const FaceModel& f, double v) {
  return v * f.unit_mm;
}

TEST(DefaultHead, LoadsStrictlyAndIsWellFormed) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  testing::expect_well_formed(f);
  EXPECT_EQ(f.unit_mm, 1000);
  const int skin = f.find_part(PartKind::kSkin);
  ASSERT_GE(skin, 0);
  // The head and neck above the collar: about 4.2k vertices of the 13,380.
  EXPECT_GT(f.parts[static_cast<size_t>(skin)].vertex_count, 4000u);
  EXPECT_LT(f.parts[static_cast<size_t>(skin)].vertex_count, 4600u);
  for (PartKind k : {PartKind::kEyeLeft, PartKind::kEyeRight, PartKind::kTeethUpper,
                     PartKind::kTeethLower, PartKind::kTongue, PartKind::kOther})
    EXPECT_GE(f.find_part(k), 0) << part_kind_name(k);
  EXPECT_GE(f.parts[static_cast<size_t>(f.find_part(PartKind::kEyeLeft))].texture, 0);
  for (const FeaturePoint& fp : f.feature_points) EXPECT_TRUE(fp.present);
}

TEST(DefaultHead, FapusAreHuman) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const double k = 1024 * f.unit_mm;
  EXPECT_GE(f.fapus.irisd * k, 8);
  EXPECT_LE(f.fapus.irisd * k, 14);
  EXPECT_GE(f.fapus.es * k, 50);
  EXPECT_LE(f.fapus.es * k, 70);
  EXPECT_GE(f.fapus.ens * k, 35);
  EXPECT_LE(f.fapus.ens * k, 55);
  EXPECT_GE(f.fapus.mns * k, 12);
  EXPECT_LE(f.fapus.mns * k, 25);
  EXPECT_GE(f.fapus.mw * k, 40);
  EXPECT_LE(f.fapus.mw * k, 60);
}

TEST(DefaultHead, MidlinePointsAreOnTheMidline) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  for (const auto& info : fapu::feature_points()) {
    if (is_midline_feature_point(info.name)) {
      EXPECT_LT(std::abs(mm(f, f.feature_point(info.name)->position.x)), 2.0) << info.name;
    }
  }
}

TEST(DefaultHead, LeftRightPairsMirror) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  for (const auto& info : fapu::feature_points()) {
    if (is_midline_feature_point(info.name)) continue;
    const auto& p = f.feature_point(info.name)->position;
    const auto& q = f.feature_point(mirror_feature_point(info.name))->position;
    const double d =
        std::sqrt(std::pow(p.x + q.x, 2) + std::pow(p.y - q.y, 2) + std::pow(p.z - q.z, 2));
    EXPECT_LT(mm(f, d), 3.0) << info.name << " / " << mirror_feature_point(info.name);
  }
  // The face's left is +x.
  EXPECT_GT(f.feature_point("3.5")->position.x, 0);
  EXPECT_GT(f.feature_point("3.7")->position.x, f.feature_point("3.11")->position.x);
  EXPECT_GT(f.feature_point("10.1")->position.x, 0);
}

TEST(DefaultHead, FeaturePointsOnTheirParts) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const auto kind = [&](const char* n) {
    return f.parts[f.vertex_part[static_cast<size_t>(f.feature_point(n)->vertex)]].kind;
  };
  EXPECT_EQ(kind("3.5"), PartKind::kEyeLeft);
  EXPECT_EQ(kind("3.6"), PartKind::kEyeRight);
  EXPECT_EQ(kind("9.8"), PartKind::kTeethUpper);
  EXPECT_EQ(kind("9.9"), PartKind::kTeethLower);
  EXPECT_EQ(kind("6.1"), PartKind::kTongue);
  EXPECT_EQ(f.feature_point("7.1")->vertex, -1);
  for (const char* n : {"2.1", "2.2", "3.1", "8.3", "9.15", "10.5", "11.1"})
    EXPECT_EQ(kind(n), PartKind::kSkin) << n;
  // Anatomical order along the face.
  const auto y = [&](const char* n) { return f.feature_point(n)->position.y; };
  EXPECT_GT(y("11.4"), y("11.1"));
  EXPECT_GT(y("11.1"), y("4.3"));
  EXPECT_GT(y("4.3"), y("3.1"));
  EXPECT_GT(y("3.1"), y("3.3"));
  EXPECT_GT(y("3.3"), y("9.3"));
  EXPECT_GT(y("9.3"), y("9.15"));
  EXPECT_GT(y("9.15"), y("8.1"));
  EXPECT_GT(y("8.1"), y("2.2"));
  EXPECT_GE(y("2.2"), y("2.3"));
  EXPECT_GT(y("2.3"), y("8.2"));
  EXPECT_GT(y("8.2"), y("2.10"));
  EXPECT_GT(y("2.10"), y("2.1"));
  EXPECT_GT(y("9.8"), y("9.10"));
  EXPECT_GT(y("9.11"), y("9.9"));
  EXPECT_GT(f.feature_point("9.3")->position.z, f.feature_point("9.15")->position.z);
}

// Each eye's iris is a flat disc across the gaze with the pupil point at its centre, under
// a clear cornea (colour alpha 0) that bulges 1 to 3 mm in front of it: the pupil is where
// an iris is, so seen from the side it stays at the iris's centre (painted on the cornea,
// 1.9 mm in front of the iris's plane, it slid across the iris: parallax).
TEST(DefaultHead, TheIrisIsAFlatDiscBehindAClearCornea) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  for (const char* pupil : {"3.5", "3.6"}) {
    const FeaturePoint* fp = f.feature_point(pupil);
    const Part& e = f.parts[f.vertex_part[static_cast<size_t>(fp->vertex)]];
    const auto clear = [&](uint32_t v) { return f.colors[4 * size_t{v} + 3] < 0.5f; };
    EXPECT_FALSE(clear(static_cast<uint32_t>(fp->vertex))) << pupil;
    const auto p = [&](uint32_t v) {
      return std::array<double, 3>{f.positions[3 * v], f.positions[3 * v + 1],
                                   f.positions[3 * v + 2]};
    };
    const auto pc = p(static_cast<uint32_t>(fp->vertex));
    // The opaque vertices within 4 mm of the gaze axis (the iris is about 5 mm across its
    // radius): the plane through them (least squares, z = a x + b y + c).
    std::vector<std::array<double, 3>> disc, cornea;
    for (uint32_t v = e.first_vertex; v < e.first_vertex + e.vertex_count; ++v) {
      const auto q = p(v);
      const std::array<double, 3> d{mm(f, q[0] - pc[0]), mm(f, q[1] - pc[1]), mm(f, q[2] - pc[2])};
      if (std::hypot(d[0], d[1]) > 4.0) continue;
      (clear(v) ? cornea : disc).push_back(d);
    }
    ASSERT_GT(disc.size(), 30u) << pupil;
    ASSERT_GT(cornea.size(), 30u) << pupil;
    double m[3][4] = {};
    for (const auto& d : disc) {
      const double row[3] = {d[0], d[1], 1};
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) m[i][j] += row[i] * row[j];
        m[i][3] += row[i] * d[2];
      }
    }
    for (int i = 0; i < 3; ++i)
      for (int r = 0; r < 3; ++r)
        if (r != i) {
          const double k = m[r][i] / m[i][i];
          for (int c = 0; c < 4; ++c) m[r][c] -= k * m[i][c];
        }
    const double a = m[0][3] / m[0][0], b = m[1][3] / m[1][1], c = m[2][3] / m[2][2];
    const auto height = [&](const std::array<double, 3>& d) {
      return d[2] - (a * d[0] + b * d[1] + c);
    };
    // Flat within 0.05 mm, across the gaze within 10 degrees, through the pupil point.
    double flat = 0;
    for (const auto& d : disc) flat = std::max(flat, std::abs(height(d)));
    EXPECT_LT(flat, 0.05) << pupil;
    EXPECT_LT(std::hypot(a, b), std::tan(10 * std::acos(-1.0) / 180)) << pupil;
    EXPECT_NEAR(c, 0, 0.05) << pupil;
    // The cornea in front of it, 1 to 3 mm at the most.
    double lo = 1e300, apex = -1e300;
    for (const auto& d : cornea) lo = std::min(lo, height(d)), apex = std::max(apex, height(d));
    EXPECT_GT(lo, 0.0) << pupil;
    EXPECT_GT(apex, 1.0) << pupil;
    EXPECT_LT(apex, 3.0) << pupil;
  }
}

TEST(DefaultHead, RegionsOfKeyPoints) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const auto region = [&](const char* n) {
    return f.vertex_region[static_cast<size_t>(f.feature_point(n)->vertex)];
  };
  EXPECT_EQ(region("3.5"), Region::kEyeballLeft);
  EXPECT_EQ(region("3.1"), Region::kEyelidLeft);
  EXPECT_EQ(region("3.4"), Region::kEyelidRight);
  EXPECT_EQ(region("9.3"), Region::kNose);
  EXPECT_EQ(region("2.2"), Region::kUpperMouth);
  EXPECT_EQ(region("8.1"), Region::kUpperMouth);
  EXPECT_EQ(region("2.3"), Region::kLowerMouth);
  EXPECT_EQ(region("2.1"), Region::kLowerMouth);
  EXPECT_EQ(region("4.3"), Region::kForehead);
  EXPECT_EQ(region("5.1"), Region::kCheekLeft);
  EXPECT_EQ(region("5.2"), Region::kCheekRight);
  EXPECT_EQ(region("10.1"), Region::kEars);
  EXPECT_EQ(region("11.6"), Region::kRemainder);
}

// The committed table itself: all 84 points, each a vertex of a named part or a position.
TEST(DefaultHeadTable, HasAll84) {
  std::ifstream in(std::string(M4FACE_SOURCE_DIR) + "/tools/headgen/feature_points.json");
  ASSERT_TRUE(in);
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("points"));
  EXPECT_EQ(j["points"].size(), 84u);
  for (const auto& info : fapu::feature_points()) {
    ASSERT_TRUE(j["points"].contains(std::string(info.name))) << info.name;
    const auto& e = j["points"][std::string(info.name)];
    EXPECT_TRUE(e.contains("position") || (e.contains("part") && e.contains("vertex")))
        << info.name;
  }
}

// Where the lips touch, the default head's upper-lip contact row lies below the split
// height between 2.2 and 2.3; the lips are told apart along the mesh, so every mouth
// vertex next to 2.2 is upper lip and every one next to 2.3 is lower lip.
TEST(DefaultHead, LipsAreSplitAlongTheMeshWhereTheyTouch) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const auto is_mouth = [&](uint32_t v) {
    return f.vertex_region[v] == Region::kUpperMouth || f.vertex_region[v] == Region::kLowerMouth;
  };
  int checked = 0;
  for (const auto& [fp, lip] :
       {std::pair{"2.2", Region::kUpperMouth}, std::pair{"2.3", Region::kLowerMouth}}) {
    const auto centre = static_cast<uint32_t>(f.feature_point(fp)->vertex);
    for (size_t t = 0; t < f.triangle_count(); ++t) {
      const uint32_t* tri = &f.triangles[3 * t];
      if (tri[0] != centre && tri[1] != centre && tri[2] != centre) continue;
      for (int i = 0; i < 3; ++i) {
        if (!is_mouth(tri[i])) continue;
        EXPECT_EQ(region_name(f.vertex_region[tri[i]]), region_name(lip))
            << "vertex " << tri[i] << " next to " << fp;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 8);
}

// The mouth's inside is dark wherever the open mouth shows it: every skin vertex more than
// 2 cm behind the inner lips, within their width and 3 cm of the slit (the palate, the
// gum ridges, the throat's back wall 10 cm in, which faces the mouth and caught the key
// light as pale flesh between the teeth when it kept the skin's colour).
TEST(DefaultHead, TheMouthsInsideIsDark) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const auto P = [&](const char* n) { return f.feature_point(n)->position; };
  const double z_lips = std::max(P("2.2").z, P("2.3").z);
  const double y_slit = 0.5 * (P("2.2").y + P("2.3").y);
  const double half_w = 0.5 * std::abs(P("2.4").x - P("2.5").x);
  const Part& skin = f.parts[static_cast<size_t>(f.find_part(PartKind::kSkin))];
  int inside = 0, pale = 0;
  for (uint32_t v = skin.first_vertex; v < skin.first_vertex + skin.vertex_count; ++v) {
    const float* p = &f.positions[3 * v];
    if (std::abs(p[0]) > half_w || std::abs(p[1] - y_slit) > 0.03 / f.unit_mm * 1000 ||
        p[2] > z_lips - 0.02 / f.unit_mm * 1000 || p[2] < z_lips - 0.13 / f.unit_mm * 1000)
      continue;
    ++inside;
    const float* c = &f.colors[4 * v];
    if (std::max({c[0], c[1], c[2]}) > 0.15f) {
      ++pale;
      ADD_FAILURE() << "skin vertex " << v << " inside the mouth is pale: " << c[0] << " " << c[1]
                    << " " << c[2] << " at " << mm(f, z_lips - p[2]) << " mm behind the lips";
      if (pale > 5) break;
    }
  }
  EXPECT_GT(inside, 50);
}

// The lower lip at neutral is no taller than the upper one by more than a tenth (the
// MakeHuman one was 17% taller and fuller: heavy, headgen's slim_lower_lip), and sits
// behind it.
TEST(DefaultHead, TheLowerLipIsNotHeavy) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const auto P = [&](const char* n) { return f.feature_point(n)->position; };
  const double upper = P("8.1").y - P("2.2").y, lower = P("2.3").y - P("8.2").y;
  EXPECT_GT(lower / upper, 0.85);
  EXPECT_LT(lower / upper, 1.1) << "upper lip " << mm(f, upper) << " mm, lower " << mm(f, lower);
  EXPECT_GT(mm(f, P("8.1").z - P("8.2").z), 4.5);
}

// The hairline is soft: the skin within 12 mm below it (11.1) is darkened toward the hair (baked in
// the vertex colours), the forehead further down is not.
TEST(DefaultHead, TheHairlineIsSoft) {
  REQUIRE_DEFAULT_HEAD();
  const FaceModel& f = *default_head();
  const fapu::Point3 h = f.feature_point("11.1")->position;
  const Part& skin = f.parts[static_cast<size_t>(f.find_part(PartKind::kSkin))];
  const double mm1 = 1 / f.unit_mm;
  double near = 0, far = 0;
  int n_near = 0, n_far = 0;
  for (uint32_t v = skin.first_vertex; v < skin.first_vertex + skin.vertex_count; ++v) {
    const float* p = &f.positions[3 * v];
    if (std::abs(p[0] - h.x) > 25 * mm1 || p[2] < h.z - 20 * mm1) continue;
    const float* c = &f.colors[4 * v];
    const double lum = 0.3 * c[0] + 0.59 * c[1] + 0.11 * c[2];
    const double below = h.y - p[1];
    if (below > 1 * mm1 && below < 12 * mm1) near += lum, ++n_near;
    if (below > 25 * mm1 && below < 40 * mm1) far += lum, ++n_far;
  }
  ASSERT_GT(n_near, 0);
  ASSERT_GT(n_far, 0);
  EXPECT_LT(near / n_near, 0.9 * far / n_far);
}

}  // namespace
}  // namespace m4face::face
