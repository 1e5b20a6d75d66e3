#include "m4face/drive/high_level.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace m4face::drive {
namespace {

int fap_n(const char* name) {
  return *fapu::fap_by_name(name);
}

TEST(HighLevel, NeutralEntriesAreZeroAndTheOthersAreNot) {
  const HighLevelTable& t = HighLevelTable::standard();
  EXPECT_EQ(t.visemes[0], FapValues{});
  EXPECT_EQ(t.expressions[0], FapValues{});
  for (int i = 1; i < fapu::kNumVisemes; ++i) EXPECT_NE(t.visemes[i], FapValues{}) << i;
  for (int i = 1; i < fapu::kNumExpressions; ++i) EXPECT_NE(t.expressions[i], FapValues{}) << i;
}

TEST(HighLevel, EntriesFollowPhoneticsAndAnatomy) {
  const HighLevelTable& t = HighLevelTable::standard();
  const int jaw = fap_n("open_jaw");
  // aa opens the jaw widest of all visemes; PP keeps it closed.
  for (int i = 0; i < fapu::kNumVisemes; ++i)
    if (i != 10) {
      EXPECT_LT(t.visemes[i].get(jaw), t.visemes[10].get(jaw)) << i;
    }
  EXPECT_EQ(t.visemes[1].get(jaw), 0);
  // Rounded visemes (CH, oh, ou) narrow the mouth and protrude the lips; ih spreads it.
  for (int i : {6, 13, 14}) {
    EXPECT_LT(t.visemes[i].get(fap_n("stretch_l_cornerlip")), 0) << i;
    EXPECT_GT(t.visemes[i].get(fap_n("push_t_lip")), 0) << i;
  }
  EXPECT_GT(t.visemes[12].get(fap_n("stretch_l_cornerlip")), 0);
  // Tongue tip up for DD and nn, body up for kk, tip forward for TH.
  EXPECT_GT(t.visemes[4].get(fap_n("raise_tongue_tip")), 0);
  EXPECT_GT(t.visemes[8].get(fap_n("raise_tongue_tip")), 0);
  EXPECT_GT(t.visemes[5].get(fap_n("raise_tongue")), 0);
  EXPECT_GT(t.visemes[3].get(fap_n("thrust_tongue_tip")), 0);
  // Joy raises the lip corners, sadness lowers them; anger lowers the inner brows, sadness
  // and fear raise them; surprise opens the jaw and raises the upper lids.
  EXPECT_GT(t.expressions[1].get(fap_n("raise_l_cornerlip")), 0);
  EXPECT_LT(t.expressions[2].get(fap_n("raise_l_cornerlip")), 0);
  EXPECT_LT(t.expressions[3].get(fap_n("raise_l_i_eyebrow")), 0);
  EXPECT_GT(t.expressions[2].get(fap_n("raise_l_i_eyebrow")), 0);
  EXPECT_GT(t.expressions[4].get(fap_n("raise_l_i_eyebrow")), 0);
  EXPECT_GT(t.expressions[6].get(jaw), 0);
  EXPECT_LT(t.expressions[6].get(fap_n("close_t_l_eyelid")), 0);
  // Symmetric where the anatomy is; disgust is asymmetric on purpose.
  for (int e : {1, 2, 3, 4, 6})
    for (int f = 3; f <= 68; ++f)
      if (int c = fapu::lr_counterpart(f); c != 0) {
        EXPECT_EQ(t.expressions[e].get(f), t.expressions[e].get(c)) << e << " " << f;
      }
  EXPECT_NE(t.expressions[5].get(fap_n("lower_t_lip_lm_o")),
            t.expressions[5].get(fap_n("lower_t_lip_rm_o")));
}

TEST(HighLevel, VisemeBlendFollowsTheStandard) {
  const HighLevelTable& t = HighLevelTable::standard();
  const int jaw = fap_n("open_jaw");
  FapValues out;
  EXPECT_TRUE(add_viseme(t, {10, 1, 63, false}, out));
  EXPECT_DOUBLE_EQ(out.get(jaw), t.visemes[10].get(jaw));
  out = {};
  EXPECT_TRUE(add_viseme(t, {10, 1, 0, false}, out));
  EXPECT_DOUBLE_EQ(out.get(jaw), t.visemes[1].get(jaw));
  out = {};
  EXPECT_TRUE(add_viseme(t, {10, 11, 21, false}, out));
  EXPECT_NEAR(out.get(jaw), t.visemes[10].get(jaw) * 21 / 63.0 + t.visemes[11].get(jaw) * 42 / 63.0,
              1e-9);
}

TEST(HighLevel, ExpressionIntensitiesAddUp) {
  const HighLevelTable& t = HighLevelTable::standard();
  const int f = fap_n("raise_l_i_eyebrow");
  FapValues out;
  EXPECT_TRUE(add_expression(t, {2, 63, 4, 0, false, false}, out));
  EXPECT_DOUBLE_EQ(out.get(f), t.expressions[2].get(f));
  out = {};
  EXPECT_TRUE(add_expression(t, {2, 21, 4, 42, false, false}, out));
  EXPECT_NEAR(out.get(f), t.expressions[2].get(f) / 3 + t.expressions[4].get(f) * 2 / 3, 1e-9);
}

TEST(HighLevel, OutOfRangeSubFieldsAreClampedAndReported) {
  const HighLevelTable& t = HighLevelTable::standard();
  const int jaw = fap_n("open_jaw");
  FapValues out;
  EXPECT_FALSE(add_viseme(t, {99, 10, 0, false}, out));  // select1 invalid: neutral
  EXPECT_DOUBLE_EQ(out.get(jaw), t.visemes[10].get(jaw));
  out = {};
  EXPECT_FALSE(add_viseme(t, {10, 0, 500, false}, out));  // blend clamped to 63
  EXPECT_DOUBLE_EQ(out.get(jaw), t.visemes[10].get(jaw));
  out = {};
  EXPECT_FALSE(add_expression(t, {6, -5, -1, 63, false, false}, out));
  EXPECT_EQ(out, FapValues{});
}

TEST(HighLevel, OverridesReplaceNamedEntries) {
  const HighLevelTable& base = HighLevelTable::standard();
  auto r = parse_high_level_overrides(
      R"({"visemes": {"aa": {"open_jaw": 900}, "5": {"44": -10}},
          "expressions": {"joy": {"stretch_l_cornerlip": 1, "stretch_r_cornerlip": 2}}})",
      base, "o.json");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->visemes[10].get(3), 900);
  EXPECT_EQ(r->visemes[10].get(fap_n("lower_t_midlip")), 0);  // the entry is replaced
  EXPECT_EQ(r->visemes[5].get(44), -10);
  EXPECT_EQ(r->expressions[1].get(6), 1);
  EXPECT_EQ(r->expressions[1].get(7), 2);
  EXPECT_EQ(r->visemes[11], base.visemes[11]);  // untouched
}

TEST(HighLevel, BadOverridesNameTheFileAndItem) {
  const HighLevelTable& base = HighLevelTable::standard();
  struct Case {
    const char* json;
    ErrorKind kind;
    const char* item;
  };
  for (const Case& c :
       {Case{"{", ErrorKind::kSyntax, ""}, Case{"[]", ErrorKind::kSyntax, ""},
        Case{R"({"colour": {}})", ErrorKind::kInvalid, "colour"},
        Case{R"({"visemes": {"zz": {}}})", ErrorKind::kInvalid, "visemes.zz"},
        Case{R"({"visemes": {"15": {}}})", ErrorKind::kInvalid, "visemes.15"},
        Case{R"({"visemes": {"aa": 3}})", ErrorKind::kSyntax, "visemes.aa"},
        Case{R"({"visemes": {"aa": {"viseme": 1}}})", ErrorKind::kInvalid, "visemes.aa.viseme"},
        Case{R"({"visemes": {"aa": {"69": 1}}})", ErrorKind::kInvalid, "visemes.aa.69"},
        Case{R"({"expressions": {"joy": {"open_jaw": "x"}}})", ErrorKind::kSyntax,
             "expressions.joy.open_jaw"},
        Case{R"({"expressions": {"joy": {"open_jaw": 1e9}}})", ErrorKind::kOutOfRange,
             "expressions.joy.open_jaw"}}) {
    auto r = parse_high_level_overrides(c.json, base, "bad.json");
    ASSERT_FALSE(r.ok()) << c.json;
    EXPECT_EQ(r.error().kind, c.kind) << c.json;
    EXPECT_EQ(r.error().where.file, "bad.json");
    EXPECT_EQ(r.error().where.item, c.item) << c.json;
  }
}

TEST(HighLevel, LoadsOverridesFromAFile) {
  std::string path = std::string(M4FACE_BINARY_DIR) + "/test_drive_overrides.json";
  {
    std::ofstream out(path);
    out << R"({"expressions": {"surprise": {"open_jaw": 10}}})";
  }
  auto r = load_high_level_overrides(path, HighLevelTable::standard());
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->expressions[6].get(3), 10);
  auto missing = load_high_level_overrides(path + ".absent", HighLevelTable::standard());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().kind, ErrorKind::kIo);
  // Checked before reading, by base/read_file.h's one check and in its words (the file's
  // own check said "larger than 4194304 bytes", without the file's size).
  std::filesystem::resize_file(path, kMaxOverridesBytes + 1);  // sparse: no disk used
  auto big = load_high_level_overrides(path, HighLevelTable::standard());
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(big.error().to_string(),
            path +
                ": 4194305 bytes, more than the viseme and expression file limit of 4194304 "
                "bytes");
  EXPECT_EQ(load_high_level_overrides("/dev/zero", HighLevelTable::standard()).error().to_string(),
            "/dev/zero: not a regular file");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace m4face::drive
