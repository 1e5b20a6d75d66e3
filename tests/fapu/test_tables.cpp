// Pins the standard's tables (spec §1, §3, §4, §7.1) so that an edit of tables.cpp that
// changes a value the codec or the player relies on fails here first.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "m4face/fapu/tables.h"

namespace m4face::fapu {
namespace {

TEST(FapTable, NumbersAreOneBasedAndInOrder) {
  auto t = fap_table();
  ASSERT_EQ(t.size(), 68u);
  for (int i = 0; i < kNumFaps; ++i) {
    EXPECT_EQ(t[static_cast<size_t>(i)].number, i + 1);
    EXPECT_EQ(&fap(i + 1), &t[static_cast<size_t>(i)]);
  }
  EXPECT_FALSE(is_valid_fap(0));
  EXPECT_FALSE(is_valid_fap(69));
}

// Spec §1.2, "QP array in code order (FAP 1...68)", [V-enc] fba_cooondef_QP.
TEST(FapTable, QuantiserStepsAreTheReferenceArray) {
  const std::vector<int> expected = {
      1,   1,   4,   2,   2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 1, 128,
      128, 128, 128, 1,   1, 1, 1, 2, 2, 2, 2, 2, 2, 1, 1, 2, 2, 2, 2, 1, 1, 1, 1,
      512, 170, 170, 170, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1};
  ASSERT_EQ(expected.size(), 68u);
  for (int f = 1; f <= kNumFaps; ++f)
    EXPECT_EQ(fap(f).qp, expected[static_cast<size_t>(f - 1)]) << "FAP " << f;
}

TEST(FapTable, GroupSizes) {
  const int sizes[kNumGroups] = {2, 16, 12, 8, 4, 5, 3, 10, 4, 4};
  int next = 1;
  for (int g = 1; g <= kNumGroups; ++g) {
    const FapGroup& grp = fap_group(g);
    EXPECT_EQ(grp.number, g);
    EXPECT_EQ(grp.size(), sizes[g - 1]) << "group " << g;
    EXPECT_EQ(grp.first_fap, next) << "group " << g;
    next = grp.last_fap + 1;
    for (int f = grp.first_fap; f <= grp.last_fap; ++f) EXPECT_EQ(fap(f).group, g) << "FAP " << f;
  }
  EXPECT_EQ(next, kNumFaps + 1);
}

TEST(FapTable, UnidirectionalSet) {
  std::set<int> uni;
  for (const FapInfo& f : fap_table())
    if (f.unidirectional) uni.insert(f.number);
  EXPECT_EQ(uni, (std::set<int>{3, 14, 41, 42, 47}));
}

TEST(FapTable, NamesAreUniqueAndFound) {
  std::set<std::string_view> names;
  for (const FapInfo& f : fap_table()) {
    EXPECT_FALSE(f.name.empty());
    EXPECT_FALSE(f.description.empty());
    EXPECT_TRUE(names.insert(f.name).second) << "duplicate name " << f.name;
    EXPECT_EQ(fap_by_name(f.name), f.number);
  }
  EXPECT_EQ(fap_by_name("open_jaw"), 3);
  EXPECT_EQ(fap_by_name("pull_r_ear"), 68);
  EXPECT_FALSE(fap_by_name("no_such_fap").has_value());
}

TEST(FapTable, RangesArePositiveAndPredictiveWithinIntra) {
  for (const FapInfo& f : fap_table()) {
    EXPECT_GT(f.qp, 0) << "FAP " << f.number;
    EXPECT_GT(f.i_max, 0) << "FAP " << f.number;
    EXPECT_GT(f.p_max, 0) << "FAP " << f.number;
    EXPECT_LE(f.p_max, f.i_max) << "FAP " << f.number;
  }
  // A few values the spec's table states (§1.2, [V-dec] init()).
  EXPECT_EQ(fap(3).i_max, 1080);
  EXPECT_EQ(fap(3).p_max, 360);
  EXPECT_EQ(fap(5).i_max, 1860);
  EXPECT_EQ(fap(63).i_max, 680);
  EXPECT_EQ(fap(48).i_max, 1860);
}

TEST(FapTable, UnitsAndHighLevelFaps) {
  for (int f = 1; f <= 2; ++f) {
    EXPECT_EQ(fap(f).unit, Unit::kNone);
    EXPECT_EQ(fap(f).motion, Motion::kHighLevel);
    EXPECT_TRUE(fap(f).feature_point.empty());
  }
  for (int f = 3; f <= kNumFaps; ++f) EXPECT_NE(fap(f).unit, Unit::kNone) << "FAP " << f;
  // Spec §1.3a: FAP 19 is IRISD (Xface's MNS is a bug).
  for (int f = 19; f <= 22; ++f) EXPECT_EQ(fap(f).unit, Unit::kIRISD) << "FAP " << f;
  for (int f : {23, 24, 25, 26, 47, 48, 49, 50}) EXPECT_EQ(fap(f).unit, Unit::kAU) << "FAP " << f;
  EXPECT_EQ(unit_name(Unit::kMNS), "MNS");
  EXPECT_EQ(unit_name(Unit::kNone), "na");
}

TEST(FapTable, FeaturePointsExistInTheFapsGroup) {
  for (int f = 3; f <= kNumFaps; ++f) {
    auto idx = feature_point_index(fap(f).feature_point);
    ASSERT_TRUE(idx.has_value()) << "FAP " << f << " point '" << fap(f).feature_point << "'";
    // FAP groups 2..10 drive feature-point groups 2..10 (spec §3, last paragraph).
    EXPECT_EQ(feature_points()[static_cast<size_t>(*idx)].group, fap(f).group) << "FAP " << f;
  }
}

// Swaps the "_l_"/"_r_" and "_lm"/"_rm" words of a FAP name.
std::string swap_left_right(const std::string& name) {
  std::string out, word;
  auto flush = [&] {
    if (word == "l")
      word = "r";
    else if (word == "r")
      word = "l";
    else if (word == "lm")
      word = "rm";
    else if (word == "rm")
      word = "lm";
    out += word;
    word.clear();
  };
  for (char c : name) {
    if (c == '_') {
      flush();
      out += '_';
    } else {
      word += c;
    }
  }
  flush();
  return out;
}

// The L/R pairs are exactly the FAPs whose names differ by l <-> r (spec §7.1 list).
TEST(Counterparts, LeftRightPairsFollowTheNames) {
  int paired = 0;
  for (int f = 1; f <= kNumFaps; ++f) {
    const std::string name(fap(f).name);
    const std::string other = swap_left_right(name);
    const int c = lr_counterpart(f);
    if (other == name) {
      EXPECT_EQ(c, 0) << "FAP " << f << " " << name;
      continue;
    }
    auto expected = fap_by_name(other);
    ASSERT_TRUE(expected.has_value()) << other;
    EXPECT_EQ(c, *expected) << "FAP " << f << " " << name;
    EXPECT_EQ(lr_counterpart(c), f) << "not symmetric at FAP " << f;
    ++paired;
  }
  EXPECT_EQ(paired, 46);  // 23 pairs
  EXPECT_EQ(lr_counterpart(0), 0);
  EXPECT_EQ(lr_counterpart(69), 0);
}

// Inner lip FAP n (4..13) pairs with the outer FAP named n's name + "_o" (spec §7.1).
TEST(Counterparts, InnerOuterLipPairs) {
  int paired = 0;
  for (int f = 1; f <= kNumFaps; ++f) {
    const int c = lip_counterpart(f);
    if (f >= 4 && f <= 13) {
      EXPECT_EQ(c, fap_by_name(std::string(fap(f).name) + "_o").value_or(-1)) << "FAP " << f;
    } else if (f >= 51 && f <= 60) {
      EXPECT_EQ(std::string(fap(c).name) + "_o", fap(f).name) << "FAP " << f;
    } else {
      EXPECT_EQ(c, 0) << "FAP " << f;
      continue;
    }
    EXPECT_EQ(lip_counterpart(c), f) << "not symmetric at FAP " << f;
    ++paired;
  }
  EXPECT_EQ(paired, 20);
}

TEST(FeaturePoints, CountGroupsAndOrder) {
  auto fps = feature_points();
  ASSERT_EQ(fps.size(), 84u);
  const int sizes[] = {14, 14, 6, 4, 4, 1, 10, 15, 10, 6};  // groups 2..11
  size_t i = 0;
  for (int g = 2; g <= 11; ++g) {
    for (int k = 1; k <= sizes[g - 2]; ++k, ++i) {
      ASSERT_LT(i, fps.size());
      EXPECT_EQ(fps[i].group, g);
      EXPECT_EQ(fps[i].index, k);
      EXPECT_EQ(fps[i].name, std::to_string(g) + "." + std::to_string(k));
      EXPECT_FALSE(fps[i].description.empty());
      EXPECT_EQ(feature_point_index(g, k), static_cast<int>(i));
      EXPECT_EQ(feature_point_index(fps[i].name), static_cast<int>(i));
    }
  }
  EXPECT_EQ(i, 84u);
  std::set<std::string_view> names;
  for (const auto& p : fps) EXPECT_TRUE(names.insert(p.name).second) << p.name;
  EXPECT_FALSE(feature_point_index("2.15").has_value());
  EXPECT_FALSE(feature_point_index(1, 1).has_value());
  EXPECT_FALSE(feature_point_index("12.1").has_value());
}

TEST(VisemesAndExpressions, NumbersAndNames) {
  ASSERT_EQ(visemes().size(), 15u);
  for (int i = 0; i < kNumVisemes; ++i) EXPECT_EQ(visemes()[static_cast<size_t>(i)].number, i);
  EXPECT_EQ(visemes()[0].name, "sil");
  EXPECT_EQ(visemes()[1].name, "PP");
  EXPECT_EQ(visemes()[14].name, "ou");
  const char* expr[] = {"neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise"};
  ASSERT_EQ(expressions().size(), 7u);
  for (int i = 0; i < kNumExpressions; ++i) {
    EXPECT_EQ(expressions()[static_cast<size_t>(i)].number, i);
    EXPECT_EQ(expressions()[static_cast<size_t>(i)].name, expr[i]);
  }
}

}  // namespace
}  // namespace m4face::fapu
