// The fold guard on small synthetic sheets: it unfolds what a spike of displacement or
// a squeeze folds, never moves pinned or unmoved vertices, and leaves a mild frame alone.
#include "fold_guard.h"

#include <gtest/gtest.h>

#include "alloc_counter.h"
#include "m4face/face/vec3.h"

#include <cmath>
#include <vector>

namespace m4face::deform {
namespace {

using face::operator-;

// An n x n grid of unit spacing in the xy plane, facing +z.
struct Sheet {
  int n;
  std::vector<float> neutral;
  std::vector<uint32_t> triangles;
  std::vector<uint8_t> movable;
  std::vector<int8_t> plan;

  explicit Sheet(int size) : n(size) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) neutral.insert(neutral.end(), {float(i), float(j), 0.0f});
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
        triangles.insert(triangles.end(), {a, b, c, a, c, d});
      }
    movable.assign(n * n, 1);
    plan.assign(n * n, 0);
    for (int k = 0; k < n; ++k) {  // the rim never moves
      movable[id(k, 0)] = movable[id(k, n - 1)] = movable[id(0, k)] = movable[id(n - 1, k)] = 0;
    }
  }
  uint32_t id(int i, int j) const { return static_cast<uint32_t>(j * n + i); }

  // Triangles turned over: deformed normal against the neutral one.
  int flipped(const std::vector<float>& x) const {
    int count = 0;
    auto normal = [&](const std::vector<float>& p, size_t t) {
      const face::Vec3 a = face::vertex(p, triangles[t]);
      return face::cross(face::vertex(p, triangles[t + 1]) - a,
                         face::vertex(p, triangles[t + 2]) - a);
    };
    for (size_t t = 0; t < triangles.size(); t += 3) {
      if (face::dot(normal(neutral, t), normal(x, t)) <= 0) ++count;
    }
    return count;
  }
};

TEST(FoldGuard, UnfoldsASpikeAndKeepsThePinnedPoint) {
  Sheet s(31);
  const uint32_t centre = s.id(15, 15);
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  held[centre] = 1;  // a feature point its FAP moves
  std::vector<float> x = s.neutral;
  x[3 * centre] += 4.0f;  // moves 4 spacings past its one-ring, which stays
  ASSERT_GT(s.flipped(x), 0);
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  EXPECT_GT(guard.apply(x.data(), 3, 1, held.data()), 0u);
  EXPECT_EQ(s.flipped(x), 0);
  EXPECT_FLOAT_EQ(x[3 * centre], 19.0f);
  for (int k = 0; k < s.n; ++k) EXPECT_FLOAT_EQ(x[3 * s.id(k, 0)], float(k));
}

TEST(FoldGuard, UnfoldsAStepSqueezedAgainstTheRim) {
  Sheet s(31);
  std::vector<float> x = s.neutral;
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  for (int j = 10; j <= 20; ++j)
    for (int i = 14; i <= 16; ++i) {
      held[s.id(i, j)] = 1;
      x[3 * s.id(i, j)] += 8.0f;  // a held bar pushed 8 spacings right, 14 from the rim
    }
  ASSERT_GT(s.flipped(x), 0);
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  guard.apply(x.data(), 3, 1, held.data());
  EXPECT_EQ(s.flipped(x), 0);
}

TEST(FoldGuard, LeavesMildFramesAndUnmovedPlansAlone) {
  Sheet s(21);
  const uint32_t centre = s.id(10, 10);
  s.movable[centre] = 0;
  std::vector<float> x = s.neutral;
  x[3 * centre] += 0.3f;  // squeezes nothing below the threshold
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  EXPECT_EQ(guard.apply(x.data(), 3, 1), 0u);
  EXPECT_FLOAT_EQ(x[3 * centre], 10.3f);
  x[3 * centre] += 4.0f;  // folds, but plan 0 did not move this frame
  const std::vector<float> before = x;
  EXPECT_EQ(guard.apply(x.data(), 3, 2), 0u);
  EXPECT_EQ(x, before);
}

TEST(FoldGuard, DoublesMatchFloatsAndNothingIsAllocated) {
  Sheet s(21);
  const uint32_t centre = s.id(10, 10);
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  held[centre] = 1;
  std::vector<float> x = s.neutral;
  x[3 * centre + 1] += 3.0f;
  std::vector<double> xd(x.begin(), x.end());
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  const long before = alloc_counter::allocations();
  EXPECT_GT(guard.apply(x.data(), 3, 1, held.data()), 0u);
  EXPECT_GT(guard.apply(xd.data(), 3, 1, held.data()), 0u);
  EXPECT_EQ(alloc_counter::allocations(), before);
  EXPECT_EQ(s.flipped(x), 0);
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(x[i], xd[i], 1e-4) << i;
}

// The fast path's padded float positions (4 per vertex) go through a float screen before
// the exact ratio: same result as the double reference on a sheet with folds of every
// size, and the screen lets no squeezed triangle through.
TEST(FoldGuard, PaddedFloatsMatchDoubles) {
  Sheet s(25);
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  std::vector<float> x = s.neutral;
  const int spots[4][2] = {{6, 6}, {18, 7}, {8, 17}, {16, 16}};
  for (int k = 0; k < 4; ++k) {
    const uint32_t v = s.id(spots[k][0], spots[k][1]);
    held[v] = 1;
    x[3 * v] += 0.5f + 1.2f * k;  // from a mild squeeze to a fold
    x[3 * v + 1] -= 0.3f * k;
  }
  std::vector<double> xd(x.begin(), x.end());
  std::vector<V4f> x4(x.size() / 3);
  for (size_t v = 0; v < x4.size(); ++v) x4[v] = V4f{x[3 * v], x[3 * v + 1], x[3 * v + 2], 0};
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  guard.apply(xd.data(), 3, 1, held.data());
  EXPECT_GT(guard.apply(reinterpret_cast<float*>(x4.data()), 4, 1, held.data()), 0u);
  for (size_t v = 0; v < x4.size(); ++v)
    for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(x4[v][k], xd[3 * v + k], 1e-4) << v;
  std::vector<float> flat(x.size());
  for (size_t v = 0; v < x4.size(); ++v)
    for (size_t k = 0; k < 3; ++k) flat[3 * v + k] = x4[v][k];
  EXPECT_EQ(s.flipped(flat), 0);
}

// A patch that touches no fixed vertex at all (a free-floating sheet) has no unique fill:
// the guard must still end, finite.
TEST(FoldGuard, AFreeSheetStaysFinite) {
  Sheet s(9);
  s.movable.assign(s.movable.size(), 1);
  std::vector<float> x = s.neutral;
  x[3 * s.id(4, 4)] += 5.0f;
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  guard.apply(x.data(), 3, 1);
  for (float v : x) EXPECT_TRUE(std::isfinite(v));
}

// A held bar pushed 11 spacings towards the rim, 3 short of it: every linear fill folds
// the skin in front of it (the fills give up and leave the DFFD), the untangler does not,
// on a flat sheet and on a curved one; the bar stays where it was put, the rim still,
// and nothing is allocated.
TEST(FoldGuard, UntanglesWhatNoFillCan) {
  for (float bump : {0.0f, 0.05f}) {
    Sheet s(31);
    for (size_t v = 0; v < s.neutral.size() / 3; ++v) {
      const float dx = s.neutral[3 * v] - 15, dy = s.neutral[3 * v + 1] - 15;
      s.neutral[3 * v + 2] = -bump * (dx * dx + dy * dy) / 15;
    }
    std::vector<float> x = s.neutral;
    std::vector<uint8_t> held(s.neutral.size() / 3, 0);
    for (int j = 12; j <= 18; ++j) {
      held[s.id(15, j)] = 1;
      x[3 * s.id(15, j)] += 11.0f;
    }
    const std::vector<float> start = x;
    ASSERT_GT(s.flipped(x), 0);
    FoldGuard fills_only(s.neutral, s.triangles, s.movable, s.plan);
    fills_only.set_untangle(false);
    fills_only.apply(x.data(), 3, 1, held.data());
    EXPECT_GT(s.flipped(x), 0) << bump;

    x = start;
    FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
    const long before = alloc_counter::allocations();
    EXPECT_GT(guard.apply(x.data(), 3, 1, held.data()), 0u);
    EXPECT_EQ(alloc_counter::allocations(), before);
    EXPECT_EQ(s.flipped(x), 0) << bump;
    for (int j = 12; j <= 18; ++j)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(x[3 * s.id(15, j) + k], start[3 * s.id(15, j) + k]);
    for (size_t v = 0; v < x.size() / 3; ++v) {
      if (s.movable[v]) continue;
      for (int k = 0; k < 3; ++k) EXPECT_EQ(x[3 * v + k], start[3 * v + k]) << v;
    }
  }
}

// The guard keeps per-pass state between its steps (the untangler's energy, whether a
// pass met a vertex that only giving way frees): none of it may leak from one frame into
// the next. One guard over a sequence of folding frames, some repeated, gives each frame
// exactly what a fresh guard gives it.
TEST(FoldGuard, AFrameGetsWhatAFreshGuardGivesIt) {
  Sheet s(25);
  std::vector<uint8_t> give_way(s.movable);
  for (int j = 1; j + 1 < s.n; ++j) {
    s.movable[s.id(16, j)] = 0;  // a border line, which may give way
    give_way[s.id(16, j)] = 1;
  }
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  for (int j = 9; j <= 15; ++j) held[s.id(12, j)] = 1;
  auto frame = [&](float push) {
    std::vector<float> x = s.neutral;
    for (int j = 9; j <= 15; ++j) x[3 * s.id(12, j)] += push;
    return x;
  };
  FoldGuard shared(s.neutral, s.triangles, s.movable, s.plan, give_way);
  int folding = 0;
  for (float push : {9.0f, 2.5f, 4.6f, 9.0f, 0.5f, 4.6f, 6.0f}) {
    std::vector<float> a = frame(push), b = frame(push);
    folding += s.flipped(a) > 0;
    FoldGuard fresh(s.neutral, s.triangles, s.movable, s.plan, give_way);
    const size_t na = shared.apply(a.data(), 3, 1, held.data());
    const size_t nb = fresh.apply(b.data(), 3, 1, held.data());
    EXPECT_EQ(na, nb) << push;
    EXPECT_EQ(shared.gave_way(), fresh.gave_way()) << push;
    for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << push << " at " << i;
  }
  EXPECT_GE(folding, 5);
}

// Skin of a plan that did not move this frame stays exactly where it is, even where the
// moving plan cannot unfold without it (the bar is pushed into the still half).
TEST(FoldGuard, TheUntanglerLeavesStillPlansAlone) {
  Sheet s(31);
  for (int j = 0; j < s.n; ++j)
    for (int i = 20; i < s.n; ++i) s.plan[s.id(i, j)] = 1;
  std::vector<float> x = s.neutral;
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  for (int j = 12; j <= 18; ++j) {
    held[s.id(15, j)] = 1;
    x[3 * s.id(15, j)] += 7.0f;  // 2 spacings into plan 1
  }
  const std::vector<float> start = x;
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan);
  guard.apply(x.data(), 3, 1, held.data());
  for (size_t v = 0; v < x.size() / 3; ++v) {
    EXPECT_TRUE(std::isfinite(x[3 * v]) && std::isfinite(x[3 * v + 1]) &&
                std::isfinite(x[3 * v + 2]));
    if (s.plan[v] != 1 && !held[v]) continue;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(x[3 * v + k], start[3 * v + k]) << v;
  }
}

// A held point pushed across a line of vertices that may not move (border points): the
// triangles between it and them cannot turn back unless the line gives way, and only the
// point's one-ring may (give_way); nothing else on the line moves.
TEST(FoldGuard, TheHeldPointsOneRingGivesWay) {
  Sheet s(21);
  std::vector<uint8_t> give_way(s.movable);
  for (int j = 1; j + 1 < s.n; ++j) {
    s.movable[s.id(12, j)] = 0;  // a border line
    give_way[s.id(12, j)] = 1;
  }
  const uint32_t p = s.id(11, 10);
  std::vector<uint8_t> held(s.neutral.size() / 3, 0);
  held[p] = 1;
  std::vector<float> x = s.neutral;
  x[3 * p] += 1.6f;  // past the line
  const std::vector<float> start = x;
  ASSERT_GT(s.flipped(x), 0);

  FoldGuard stuck(s.neutral, s.triangles, s.movable, s.plan);
  stuck.apply(x.data(), 3, 1, held.data());
  EXPECT_GT(s.flipped(x), 0);
  EXPECT_EQ(stuck.gave_way(), 0u);

  x = start;
  s.plan.assign(s.plan.size(), 0);
  for (int j = 1; j + 1 < s.n; ++j) s.plan[s.id(12, j)] = 1;  // the line: a still plan
  FoldGuard guard(s.neutral, s.triangles, s.movable, s.plan, give_way);
  const long before = alloc_counter::allocations();
  guard.apply(x.data(), 3, 1, held.data());
  EXPECT_EQ(alloc_counter::allocations(), before);
  EXPECT_EQ(s.flipped(x), 0);
  EXPECT_EQ(guard.gave_way(), 2u);  // plan 1
  for (int k = 0; k < 3; ++k) EXPECT_EQ(x[3 * p + k], start[3 * p + k]);
  std::vector<uint8_t> ring(held.size(), 0);
  for (size_t t = 0; t < s.triangles.size(); t += 3)
    for (int k = 0; k < 3; ++k)
      if (s.triangles[t + k] == p)
        for (int m = 0; m < 3; ++m) ring[s.triangles[t + m]] = 1;
  for (int j = 1; j + 1 < s.n; ++j) {
    const uint32_t v = s.id(12, j);
    if (ring[v]) continue;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(x[3 * v + k], start[3 * v + k]) << j;
  }
}

}  // namespace
}  // namespace m4face::deform
