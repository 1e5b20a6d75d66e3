// The deformer: weighted DFFD, region isolation, rigid and hybrid motion, real-time mode,
// the fast path against the scalar reference, robustness, and no allocation per frame.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <set>

#include "../sanitizer_build.h"
#include "alloc_counter.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/vec3.h"
#include "rigid.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

using face::Region;

struct Frame {
  std::vector<float> positions, normals;
  explicit Frame(const face::FaceModel& f)
      : positions(f.positions.size()), normals(f.positions.size()) {}
};

Frame run(Deformer& d, const face::FaceModel& f, const std::vector<double>& disp,
          const RigidMotion& rigid = {}) {
  Frame out(f);
  d.apply(disp, rigid, out.positions, out.normals);
  return out;
}

// The distance of two vertices given by their first coordinate in flat float arrays.
double dist(const float* a, const float* b) {
  return face::distance(face::vertex(a, 0), face::vertex(b, 0));
}

class DeformerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    deformer_ = test::make_deformer(test::procedural_head(), test::procedural_design()).release();
    reference_ =
        test::make_deformer(test::procedural_head(), test::procedural_design(),
                            test::settings([](DeformSettings& s) { s.scalar_reference = true; }))
            .release();
  }
  static void TearDownTestSuite() {
    delete deformer_;
    delete reference_;
  }
  const face::FaceModel& f() const { return test::procedural_head(); }
  const ControlPointDesign& d() const { return test::procedural_design(); }
  std::vector<double> zero() const { return std::vector<double>(3 * d().points.size(), 0.0); }
  static Deformer* deformer_;
  static Deformer* reference_;
};
Deformer* DeformerTest::deformer_ = nullptr;
Deformer* DeformerTest::reference_ = nullptr;

TEST_F(DeformerTest, AllStillMovesNothing) {
  for (Deformer* def : {deformer_, reference_}) {
    const Frame out = run(*def, f(), zero());
    for (size_t i = 0; i < f().positions.size(); ++i)
      ASSERT_EQ(out.positions[i], f().positions[i]) << i;
  }
}

TEST_F(DeformerTest, DirectControlPointVertexMovesExactlyWithIt) {
  const double mns = f().fapus.mns * 1024;
  for (Deformer* def : {deformer_, reference_}) {
    for (const char* name : {"2.2", "4.3", "5.1", "9.3", "8.4"}) {
      const int c = d().find(name);
      ASSERT_GE(c, 0) << name;
      const ControlPoint& cp = d().points[static_cast<size_t>(c)];
      ASSERT_GE(cp.vertex, 0);
      std::vector<double> disp = zero();
      const double delta[3] = {0.13 * mns, -0.21 * mns, 0.07 * mns};
      for (size_t k = 0; k < 3; ++k) disp[3 * static_cast<size_t>(c) + k] = delta[k];
      const Frame out = run(*def, f(), disp);
      const size_t v = static_cast<size_t>(cp.vertex);
      for (size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(out.positions[3 * v + k], static_cast<float>(f().positions[3 * v + k] + delta[k]))
            << name;
      }
    }
  }
}

// Regions reachable from `r` through passive points.
std::set<Region> carried_from(const ControlPointDesign& d, Region r) {
  std::set<Region> reach{r};
  for (bool grew = true; grew;) {
    grew = false;
    for (const ControlPoint& cp : d.points) {
      if (cp.role == CpRole::kPassive && reach.count(cp.driver) && !reach.count(cp.region)) {
        reach.insert(cp.region);
        grew = true;
      }
    }
  }
  return reach;
}

TEST_F(DeformerTest, OtherRegionsMoveOnlyThroughPassivePoints) {
  const double mns = f().fapus.mns * 1024;
  int carried = 0;
  for (const char* name : {"4.1", "5.1", "9.1", "10.1", "2.2", "2.3", "3.1", "8.1"}) {
    const int c = d().find(name);
    ASSERT_GE(c, 0) << name;
    const Region home = d().points[static_cast<size_t>(c)].region;
    std::vector<double> disp = zero();
    disp[3 * static_cast<size_t>(c) + 1] = 0.3 * mns;
    const Frame out = run(*deformer_, f(), disp);
    const std::set<Region> reach = carried_from(d(), home);
    std::set<Region> moved;
    for (size_t v = 0; v < f().vertex_count(); ++v) {
      const bool moves = dist(&out.positions[3 * v], &f().positions[3 * v]) > 0;
      if (moves) moved.insert(f().vertex_region[v]);
      if (!reach.count(f().vertex_region[v])) {
        ASSERT_FALSE(moves) << name << " moved vertex " << v << " of "
                            << face::region_name(f().vertex_region[v]);
      }
    }
    EXPECT_TRUE(moved.count(home)) << name;
    carried += static_cast<int>(moved.size()) - 1;
  }
  EXPECT_GT(carried, 0) << "some motion is carried into a neighbouring region";
}

TEST_F(DeformerTest, LipCornerStretchIsCarriedIntoTheCheek) {
  const int c = d().find("8.3");
  const int passive = d().find("passive.cheek_left.lip");
  ASSERT_GE(c, 0);
  ASSERT_GE(passive, 0);
  std::vector<double> disp = zero();
  disp[3 * static_cast<size_t>(c)] = 0.2 * f().fapus.mw * 1024;
  const Frame out = run(*deformer_, f(), disp);
  double cheek_motion = 0;
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    if (f().vertex_region[v] == Region::kCheekLeft) {
      cheek_motion = std::max(cheek_motion, dist(&out.positions[3 * v], &f().positions[3 * v]));
    }
  }
  EXPECT_GT(cheek_motion, 1e-3 * f().fapus.mw * 1024);
  // Without its passive points (the rules' and the seam's along the lips) the cheek stays.
  face::FaceModel g = f();
  std::string removed;
  for (const ControlPoint& cp : d().points) {
    if (cp.role != CpRole::kPassive || cp.region != Region::kCheekLeft) continue;
    removed += (removed.empty() ? "" : ", ") + std::string(R"({"name": ")") + cp.name +
               R"(", "remove": true})";
  }
  g.control_point_overrides = "[" + removed + "]";
  auto d2 = design_control_points(g);
  ASSERT_TRUE(d2.ok());
  auto def2 = test::make_deformer(g, d2.value());
  std::vector<double> disp2(3 * d2->points.size(), 0.0);
  disp2[3 * static_cast<size_t>(d2->find("8.3"))] = disp[3 * static_cast<size_t>(c)];
  const Frame out2 = run(*def2, g, disp2);
  for (size_t v = 0; v < g.vertex_count(); ++v) {
    if (g.vertex_region[v] == Region::kCheekLeft) {
      ASSERT_EQ(out2.positions[3 * v], g.positions[3 * v]);
    }
  }
}

TEST_F(DeformerTest, DependentLipPointsFollowTheirKeys) {
  // Moving every key of a lip line by the same amount moves its dependents by it too.
  std::vector<double> disp = zero();
  const double dy = -0.1 * f().fapus.mns * 1024;
  for (const char* key : {"2.5", "2.7", "2.2", "2.6", "2.4"})
    disp[3 * static_cast<size_t>(d().find(key)) + 1] = dy;
  const Frame out = run(*deformer_, f(), disp);
  int checked = 0;
  for (const ControlPoint& cp : d().points) {
    if (cp.role != CpRole::kDependent || cp.name.rfind("lip.inner_upper", 0) != 0) continue;
    const size_t v = static_cast<size_t>(cp.vertex);
    EXPECT_NEAR(out.positions[3 * v + 1], f().positions[3 * v + 1] + dy, 1e-5) << cp.name;
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST_F(DeformerTest, FastPathMatchesTheScalarReference) {
  std::mt19937 rng(11);
  const double amp = 300 * f().fapus.mns;
  const double tol = 1e-5 * test::head_size(f());
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> disp = test::random_displacements(d(), amp, rng);
    RigidMotion rigid;
    std::uniform_real_distribution<double> a(-0.3, 0.3);
    rigid.head_pitch = a(rng);
    rigid.head_yaw = a(rng);
    rigid.head_roll = a(rng);
    rigid.eye_yaw = {a(rng), a(rng)};
    rigid.eye_pitch = {a(rng), a(rng)};
    rigid.jaw_open = 0.5 * amp;
    rigid.jaw_thrust = 0.1 * a(rng) * amp;
    rigid.upper_lid_close = {0.2 * amp, 0.1 * amp};
    rigid.pupil_scale = {1.2, 0.8};
    const Frame fast = run(*deformer_, f(), disp, rigid);
    const Frame ref = run(*reference_, f(), disp, rigid);
    for (size_t i = 0; i < fast.positions.size(); ++i)
      ASSERT_NEAR(fast.positions[i], ref.positions[i], tol) << i;
    for (size_t i = 0; i < fast.normals.size(); ++i)
      ASSERT_NEAR(fast.normals[i], ref.normals[i], 1e-3) << i;
  }
}

// The fold guard works on whatever skin a frame folds, after either path: its result must
// move as little as its input does (the fast path's float DFFD and the reference's double
// one differ by ~3e-5 mm). Random frames that fold the skin in many places, each one
// guarded on both paths. Before the untangler solved its steps to convergence, 3 of these
// 30 were 0.006-0.048 mm apart.
TEST_F(DeformerTest, GuardedFastPathMatchesTheReferenceOnFoldingFrames) {
  std::mt19937 rng(101);
  const double amp = 300 * f().fapus.mns;
  const double tol = 1e-5 * test::head_size(f());
  for (int trial = 0; trial < 30; ++trial) {
    const std::vector<double> disp = test::random_displacements(d(), amp, rng);
    RigidMotion rigid;
    std::uniform_real_distribution<double> a(-0.3, 0.3);
    rigid.head_pitch = a(rng);
    rigid.head_yaw = a(rng);
    rigid.jaw_open = 0.5 * amp;
    const Frame fast = run(*deformer_, f(), disp, rigid);
    const Frame ref = run(*reference_, f(), disp, rigid);
    for (size_t i = 0; i < fast.positions.size(); ++i)
      ASSERT_NEAR(fast.positions[i], ref.positions[i], tol) << "trial " << trial << ", " << i;
  }
}

TEST_F(DeformerTest, ApplyAllocatesNothing) {
  std::mt19937 rng(3);
  const std::vector<double> disp = test::random_displacements(d(), 100 * f().fapus.mns, rng);
  RigidMotion rigid;
  rigid.head_yaw = 0.2;
  rigid.jaw_open = 5;
  rigid.pupil_scale = {1.3, 1.3};
  Frame out(f());
  const long before = alloc_counter::allocations();
  deformer_->apply(disp, rigid, out.positions, out.normals);
  reference_->apply(disp, rigid, out.positions, out.normals);
  EXPECT_EQ(alloc_counter::allocations(), before);
}

TEST_F(DeformerTest, NormalsAreUnitAndFaceOutwards) {
  const Frame out = run(*deformer_, f(), zero());
  size_t agree = 0;
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    const float* n = &out.normals[3 * v];
    ASSERT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-5);
    const float* m = &f().normals[3 * v];
    if (n[0] * m[0] + n[1] * m[1] + n[2] * m[2] > 0.9f) ++agree;
  }
  EXPECT_GT(agree, f().vertex_count() * 95 / 100);
}

// Vertices of a part, as a list of indices.
std::vector<size_t> part_vertices(const face::FaceModel& f, face::PartKind kind) {
  std::vector<size_t> out;
  for (const face::Part& p : f.parts) {
    if (p.kind != kind) continue;
    for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) out.push_back(v);
  }
  return out;
}

void expect_rigid(const face::FaceModel& f, const Frame& out, const std::vector<size_t>& verts,
                  double tol) {
  ASSERT_GE(verts.size(), 4u);
  for (size_t i = 0; i < verts.size(); i += 7) {
    for (size_t j = i + 1; j < verts.size(); j += 13) {
      const double before = dist(&f.positions[3 * verts[i]], &f.positions[3 * verts[j]]);
      const double after = dist(&out.positions[3 * verts[i]], &out.positions[3 * verts[j]]);
      ASSERT_NEAR(after, before, tol);
    }
  }
}

TEST_F(DeformerTest, HeadRotationIsRigidAboveTheNeckAndTheNeckBaseStays) {
  RigidMotion rigid;
  rigid.head_pitch = 0.3;
  rigid.head_yaw = -0.5;
  rigid.head_roll = 0.2;
  const Frame out = run(*deformer_, f(), zero(), rigid);
  const double tol = 1e-5 * test::head_size(f());
  expect_rigid(f(), out, part_vertices(f(), face::PartKind::kTeethUpper), tol);
  expect_rigid(f(), out, part_vertices(f(), face::PartKind::kEyeLeft), tol);
  // Every vertex above the chin moved rigidly: distances to the nose tip are kept.
  const size_t nose = static_cast<size_t>(f().feature_point("9.3")->vertex);
  const double chin_y = f().feature_point("2.1")->position.y;
  double lowest = 1e300;
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    lowest = std::min(lowest, static_cast<double>(f().positions[3 * v + 1]));
    if (f().positions[3 * v + 1] < chin_y) continue;
    ASSERT_NEAR(dist(&out.positions[3 * v], &out.positions[3 * nose]),
                dist(&f().positions[3 * v], &f().positions[3 * nose]), tol);
  }
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    if (f().positions[3 * v + 1] == lowest) {
      for (size_t k = 0; k < 3; ++k) ASSERT_EQ(out.positions[3 * v + k], f().positions[3 * v + k]);
    }
  }
  // The pivot (7.1) is fixed, so the nose tip keeps its distance to it.
  const auto* p71 = f().feature_point("7.1");
  const float pivot[3] = {static_cast<float>(p71->position.x), static_cast<float>(p71->position.y),
                          static_cast<float>(p71->position.z)};
  EXPECT_NEAR(dist(&out.positions[3 * nose], pivot), dist(&f().positions[3 * nose], pivot), tol);
}

// The neck turns by a fraction of the head's angle about the same axis, so every neck
// vertex keeps its distance to the pivot, even at a half turn (a blend of positions
// would pull the neck through the axis and fold it flat).
TEST_F(DeformerTest, TheNeckTurnsAlongArcsEvenAtAHalfTurn) {
  const auto* p71 = f().feature_point("7.1");
  const float pivot[3] = {static_cast<float>(p71->position.x), static_cast<float>(p71->position.y),
                          static_cast<float>(p71->position.z)};
  const double tol = 1e-5 * test::head_size(f());
  for (Deformer* def : {deformer_, reference_}) {
    for (double roll : {0.4, 3.14159}) {
      RigidMotion rigid;
      rigid.head_roll = roll;
      rigid.head_pitch = roll / 3;
      const Frame out = run(*def, f(), zero(), rigid);
      for (size_t v = 0; v < f().vertex_count(); ++v) {
        ASSERT_NEAR(dist(&out.positions[3 * v], pivot), dist(&f().positions[3 * v], pivot), tol)
            << v;
      }
    }
  }
}

// A head turned further than the neck can bend without folding its inner side turns the
// neck's base too, by the excess: over a sweep to a half turn of pitch and of roll no
// vertex jumps (each step moves a vertex at most as far as the step's rotation does), the
// base stays at small angles and turns at a half turn, keeping its distance to the pivot.
TEST_F(DeformerTest, BeyondItsBendTheNeckTurnsWholeWithoutJumps) {
  const auto* p71 = f().feature_point("7.1");
  const float pivot[3] = {static_cast<float>(p71->position.x), static_cast<float>(p71->position.y),
                          static_cast<float>(p71->position.z)};
  double lowest = 1e300, reach = 0;
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    lowest = std::min(lowest, static_cast<double>(f().positions[3 * v + 1]));
    reach = std::max(reach, dist(&f().positions[3 * v], pivot));
  }
  const double tol = 1e-5 * test::head_size(f());
  for (Deformer* def : {deformer_, reference_}) {
    for (int axis = 0; axis < 2; ++axis) {
      constexpr int kSteps = 64;
      std::vector<float> prev = f().positions;
      for (int i = 1; i <= kSteps; ++i) {
        RigidMotion rigid;
        (axis == 0 ? rigid.head_pitch : rigid.head_roll) = 3.14159 * i / kSteps;
        const Frame out = run(*def, f(), zero(), rigid);
        double jump = 0;
        for (size_t k = 0; k < prev.size(); k += 3)
          jump = std::max(jump, dist(&out.positions[k], &prev[k]));
        EXPECT_LE(jump, 3.14159 / kSteps * reach * 1.05) << axis << " " << i;
        prev = out.positions;
        for (size_t v = 0; v < f().vertex_count(); ++v) {
          if (f().positions[3 * v + 1] != lowest) continue;
          const double moved = dist(&out.positions[3 * v], &f().positions[3 * v]);
          if (i <= kSteps / 8) {
            EXPECT_EQ(moved, 0) << axis << " " << i;
          }
          if (i == kSteps) {
            EXPECT_GT(moved, 0.1 * reach) << axis;
          }
          EXPECT_NEAR(dist(&out.positions[3 * v], pivot), dist(&f().positions[3 * v], pivot), tol);
        }
      }
    }
  }
}

TEST_F(DeformerTest, EyeballsRotateAboutTheirCentres) {
  RigidMotion rigid;
  rigid.eye_yaw = {0.3, -0.2};
  rigid.eye_pitch = {-0.1, 0.25};
  const Frame out = run(*deformer_, f(), zero(), rigid);
  const double tol = 1e-5 * test::head_size(f());
  for (face::PartKind kind : {face::PartKind::kEyeLeft, face::PartKind::kEyeRight}) {
    const std::vector<size_t> verts = part_vertices(f(), kind);
    expect_rigid(f(), out, verts, tol);
    std::vector<Vec3> before, after;
    for (size_t v : verts) {
      before.push_back({f().positions[3 * v], f().positions[3 * v + 1], f().positions[3 * v + 2]});
      after.push_back({out.positions[3 * v], out.positions[3 * v + 1], out.positions[3 * v + 2]});
    }
    Vec3 c0, c1;
    double r0 = 0, r1 = 0;
    ASSERT_TRUE(fit_sphere(before, c0, r0));
    ASSERT_TRUE(fit_sphere(after, c1, r1));
    EXPECT_LT(norm(c1 - c0), tol);
    EXPECT_NEAR(r1, r0, tol);
    EXPECT_NEAR(r0, 12.0, 0.5) << "the procedural eyeball has a 12 mm radius";
    // It did turn.
    double moved = 0;
    for (size_t i = 0; i < verts.size(); ++i) moved = std::max(moved, norm(after[i] - before[i]));
    EXPECT_GT(moved, 1.0);
  }
  // Nothing else moved.
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    const Region r = f().vertex_region[v];
    if (r == Region::kEyeballLeft || r == Region::kEyeballRight) continue;
    ASSERT_EQ(out.positions[3 * v], f().positions[3 * v]);
  }
}

TEST_F(DeformerTest, JawOpensAboutTheHingeCarryingLowerTeethAndTongue) {
  RigidMotion rigid;
  const double open = 0.5 * f().fapus.mns * 1024;
  rigid.jaw_open = open;
  const Frame out = run(*deformer_, f(), zero(), rigid);
  const double tol = 1e-5 * test::head_size(f());
  expect_rigid(f(), out, part_vertices(f(), face::PartKind::kTeethLower), tol);
  const std::vector<size_t> tongue = part_vertices(f(), face::PartKind::kTongue);
  expect_rigid(f(), out, tongue, tol);
  const std::vector<size_t> teeth = part_vertices(f(), face::PartKind::kTeethLower);
  double teeth_drop = 0;
  for (size_t v : teeth)
    teeth_drop = std::max(teeth_drop,
                          static_cast<double>(f().positions[3 * v + 1] - out.positions[3 * v + 1]));
  EXPECT_GT(teeth_drop, 0.3 * open);
  // The chin rides the jaw: 2.1 moves down by exactly jaw_open.
  const size_t chin = static_cast<size_t>(f().feature_point("2.1")->vertex);
  EXPECT_NEAR(out.positions[3 * chin + 1], f().positions[3 * chin + 1] - open, 1e-4);
  // Upper teeth stay.
  for (size_t v : part_vertices(f(), face::PartKind::kTeethUpper))
    ASSERT_EQ(out.positions[3 * v + 1], f().positions[3 * v + 1]);
}

// The procedural head's ear points (10.7/10.8, which place the hinge) sit only 0.54 times
// as far behind the chin as above it: rotating about them, open_jaw at 0.6 MNS0 pulled the
// chin 31 mm back for 10.5 mm down (make_rigid_setup moves such a hinge back to 1, 45
// degrees). At that ratio a small opening pulls the chin back as far as it lowers it, and
// the rotation's curvature adds to that as it grows: 1.32 at a chin drop of MNS0.
TEST_F(DeformerTest, JawOpeningPullsTheChinBackNoFurtherThanAHumanJaw) {
  const size_t chin = static_cast<size_t>(f().feature_point("2.1")->vertex);
  for (double fraction : {0.2, 0.6, 1.0}) {
    RigidMotion rigid;
    const double open = fraction * f().fapus.mns * 1024;
    rigid.jaw_open = open;
    const Frame out = run(*deformer_, f(), zero(), rigid);
    const double drop = f().positions[3 * chin + 1] - out.positions[3 * chin + 1];
    const double back = f().positions[3 * chin + 2] - out.positions[3 * chin + 2];
    EXPECT_NEAR(drop, open, 1e-4) << fraction;
    EXPECT_GT(back, 0) << fraction;           // the chin swings back, as a jaw does
    EXPECT_LE(back, 1.4 * drop) << fraction;  // 2.9 x drop at 0.6 with the ear points' hinge
  }
}

TEST_F(DeformerTest, EyelidClosesByRotationAboutTheEyeball) {
  RigidMotion rigid;
  const double close = 0.5 * f().fapus.irisd * 1024;
  rigid.upper_lid_close = {close, 0};
  const Frame out = run(*deformer_, f(), zero(), rigid);
  const size_t lid = static_cast<size_t>(f().feature_point("3.1")->vertex);
  EXPECT_NEAR(out.positions[3 * lid + 1], f().positions[3 * lid + 1] - close, 1e-4);
  // The lid point keeps its distance to the eyeball centre (a rotation about it).
  std::vector<Vec3> eye;
  for (size_t v : part_vertices(f(), face::PartKind::kEyeLeft)) {
    eye.push_back({f().positions[3 * v], f().positions[3 * v + 1], f().positions[3 * v + 2]});
  }
  Vec3 c;
  double r = 0;
  ASSERT_TRUE(fit_sphere(eye, c, r));
  const Vec3 before{f().positions[3 * lid], f().positions[3 * lid + 1], f().positions[3 * lid + 2]};
  const Vec3 after{out.positions[3 * lid], out.positions[3 * lid + 1], out.positions[3 * lid + 2]};
  EXPECT_NEAR(norm(after - c), norm(before - c), 1e-4);
  // Only the left eyelid region (and what it carries) moved; the right eye is untouched.
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    if (f().vertex_region[v] == Region::kEyelidLeft) continue;
    ASSERT_EQ(out.positions[3 * v + 1], f().positions[3 * v + 1])
        << face::region_name(f().vertex_region[v]);
  }
}

TEST_F(DeformerTest, PupilDilationStaysOnTheEyeball) {
  RigidMotion rigid;
  rigid.pupil_scale = {1.5, 1};
  const Frame out = run(*deformer_, f(), zero(), rigid);
  std::vector<Vec3> eye;
  const std::vector<size_t> verts = part_vertices(f(), face::PartKind::kEyeLeft);
  for (size_t v : verts)
    eye.push_back({f().positions[3 * v], f().positions[3 * v + 1], f().positions[3 * v + 2]});
  Vec3 c;
  double r = 0;
  ASSERT_TRUE(fit_sphere(eye, c, r));
  int moved = 0;
  for (size_t v : verts) {
    const Vec3 p{out.positions[3 * v], out.positions[3 * v + 1], out.positions[3 * v + 2]};
    const Vec3 q{f().positions[3 * v], f().positions[3 * v + 1], f().positions[3 * v + 2]};
    EXPECT_NEAR(norm(p - c), norm(q - c), 1e-3);
    if (norm(p - q) > 1e-4) ++moved;
  }
  EXPECT_GT(moved, 0);
}

TEST_F(DeformerTest, NoNanForLargeRandomMotions) {
  std::mt19937 rng(5);
  const double fapu =
      std::max({f().fapus.mns, f().fapus.mw, f().fapus.ens, f().fapus.es, f().fapus.irisd});
  // 20 trials; 2 in the sanitizer build (tests/sanitizer_build.h): each trial is one
  // random frame of the same amplitude through both deformers with the fold guard on, so
  // the first 2 of the same sequence (jaw_open's two signs, the only input that
  // alternates) run the same functions on the same kinds of extreme input. Each such frame
  // costs ~35 s there (the guard's untangler and its continuation at -O0), 4 took 296 s.
  const int trials = normal_or_sanitized(20, 2);
  for (int trial = 0; trial < trials; ++trial) {
    const std::vector<double> disp = test::random_displacements(d(), 2000 * fapu, rng);
    RigidMotion rigid;
    std::uniform_real_distribution<double> a(-3.2, 3.2);
    rigid.head_pitch = a(rng);
    rigid.head_yaw = a(rng);
    rigid.eye_yaw = {a(rng), a(rng)};
    rigid.jaw_open = 2000 * f().fapus.mns * (trial % 2 ? 1 : -1);
    rigid.upper_lid_close = {2000 * f().fapus.irisd, -2000 * f().fapus.irisd};
    rigid.lower_lid_close = {2000 * f().fapus.irisd, 0};
    rigid.pupil_scale = {3, 0.1};
    for (Deformer* def : {deformer_, reference_}) {
      const Frame out = run(*def, f(), disp, rigid);
      for (float x : out.positions) ASSERT_TRUE(std::isfinite(x));
      for (float x : out.normals) ASSERT_TRUE(std::isfinite(x));
    }
  }
}

TEST_F(DeformerTest, WrongSizesWriteNothing) {
  std::vector<float> pos(f().positions.size(), -7.0f);
  std::vector<double> short_disp(3, 0.0);
  deformer_->apply(short_disp, {}, pos, {});
  EXPECT_EQ(pos[0], -7.0f);
  std::vector<float> small(3, -7.0f);
  deformer_->apply(zero(), {}, small, {});
  EXPECT_EQ(small[0], -7.0f);
}

TEST(RealTime, SameBelowTheThresholdDifferentAbove) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  const double mns0 = f.fapus.mns * 1024;
  auto fixed = test::make_deformer(
      f, d, test::settings([](DeformSettings& s) { s.scalar_reference = true; }));
  auto slow = test::make_deformer(f, d, test::settings([&](DeformSettings& s) {
                                    s.realtime = true;
                                    s.realtime_threshold = 0.5 * mns0;
                                  }));
  std::vector<double> disp(3 * d.points.size(), 0.0);
  const size_t c = static_cast<size_t>(d.find("2.2"));
  disp[3 * c + 1] = -0.4 * mns0;  // below T
  const Frame a = run(*fixed, f, disp), b = run(*slow, f, disp);
  EXPECT_EQ(slow->recomputations(), 0);
  for (size_t i = 0; i < a.positions.size(); ++i) ASSERT_EQ(a.positions[i], b.positions[i]);

  disp[3 * c + 1] = -0.8 * mns0;  // above T: the upper mouth is recomputed
  const Frame a2 = run(*fixed, f, disp), b2 = run(*slow, f, disp);
  EXPECT_EQ(slow->recomputations(), 1);
  double diff = 0;
  for (size_t i = 0; i < a2.positions.size(); ++i)
    diff = std::max(diff, std::fabs(static_cast<double>(a2.positions[i]) - b2.positions[i]));
  // The recomputation happens about the current state, so this frame is continuous.
  EXPECT_LT(diff, 1e-4 * mns0);
  // The next frames use the new coefficients and differ.
  disp[3 * c + 1] = -1.1 * mns0;
  disp[3 * c] = 0.2 * mns0;
  const Frame a3 = run(*fixed, f, disp), b3 = run(*slow, f, disp);
  EXPECT_EQ(slow->recomputations(), 1)
      << "the point moved 0.36 MNS0 since the last computation: not above T";
  diff = 0;
  for (size_t i = 0; i < a3.positions.size(); ++i)
    diff = std::max(diff, std::fabs(static_cast<double>(a3.positions[i]) - b3.positions[i]));
  EXPECT_GT(diff, 1e-3 * mns0);
  // The direct point's vertex still follows exactly.
  const size_t v = static_cast<size_t>(d.points[c].vertex);
  EXPECT_NEAR(b3.positions[3 * v + 1], f.positions[3 * v + 1] + disp[3 * c + 1], 1e-4);
  // Back to still: real time depends on the path taken (coefficients recomputed about a
  // deformed state), so it returns near the neutral face, and the direct point exactly.
  std::fill(disp.begin(), disp.end(), 0.0);
  const Frame b4 = run(*slow, f, disp);
  EXPECT_EQ(slow->recomputations(), 2);
  for (size_t i = 0; i < b4.positions.size(); ++i)
    ASSERT_NEAR(b4.positions[i], f.positions[i], 0.15 * mns0);
  EXPECT_NEAR(b4.positions[3 * v + 1], f.positions[3 * v + 1], 1e-4);
}

TEST(Deformer, RejectsBadInput) {
  face::FaceModel f = test::procedural_head();
  ControlPointDesign d = test::procedural_design();
  EXPECT_EQ(
      Deformer::create(f, d, test::settings([](DeformSettings& s) { s.realtime_threshold = -1; }))
          .error()
          .kind,
      ErrorKind::kUsage);
  d.points[0].weight = 0;
  auto r = Deformer::create(f, d);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where.item, d.points[0].name);
  f.triangles.push_back(static_cast<uint32_t>(f.vertex_count()));
  f.triangles.push_back(0);
  f.triangles.push_back(1);
  EXPECT_EQ(Deformer::create(f, test::procedural_design()).error().kind, ErrorKind::kInvalid);
}

TEST(Deformer, GlobalDffdMovesTheFace) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  auto global =
      test::make_deformer(f, d, test::settings([](DeformSettings& s) { s.global_dffd = true; }));
  std::vector<double> disp(3 * d.points.size(), 0.0);
  const size_t c = static_cast<size_t>(d.find("2.2"));
  disp[3 * c + 1] = -2;
  const Frame out = run(*global, f, disp);
  const size_t v = static_cast<size_t>(d.points[c].vertex);
  EXPECT_EQ(out.positions[3 * v + 1], static_cast<float>(f.positions[3 * v + 1] - 2));
}

}  // namespace
}  // namespace m4face::deform
