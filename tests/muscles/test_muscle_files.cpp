// The muscle files (muscle_files.h): Waters' formats round trip, JSON sets, expressions
// and animations, and bad files fail with file:line:col.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "m4face/drive/muscle_files.h"
#include "muscle_fixture.h"

namespace m4face::drive {
namespace {

using testing::MuscleFace;

const MuscleFace& proc() {
  MuscleFace& p = testing::procedural();
  EXPECT_TRUE(p.error.empty()) << p.error;
  return p;
}

// The error's "line:col" must be as expected, and its message must contain `what`.
template <class T>
void expect_error(const Result<T>& r, int64_t line, int64_t col, const std::string& what) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where.file, "f");
  EXPECT_EQ(r.error().where.line, line) << r.error().to_string();
  EXPECT_EQ(r.error().where.column, col) << r.error().to_string();
  EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().to_string();
}

TEST(WatersMuscles, RoundTrip) {
  const MuscleSet& set = proc().set;
  const std::string text = write_waters_muscles(set);
  auto back = parse_waters_muscles(text, "f");
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  size_t k = 0;
  for (const Muscle& m : set.muscles) {
    if (m.kind != MuscleKind::kLinear) continue;
    ASSERT_LT(k, back->size());
    const Muscle& b = back->muscles[k++];
    EXPECT_EQ(b.name, m.name);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(b.attachment[i], m.attachment[i], 1e-8 * (1 + std::fabs(m.attachment[i])));
      EXPECT_NEAR(b.insertion[i], m.insertion[i], 1e-8 * (1 + std::fabs(m.insertion[i])));
    }
    EXPECT_NEAR(b.falloff_start, m.falloff_start, 1e-8 * m.falloff_start);
    EXPECT_NEAR(b.falloff_finish, m.falloff_finish, 1e-8 * m.falloff_finish);
    EXPECT_NEAR(b.zone_angle_deg, m.zone_angle_deg, 1e-8);
    EXPECT_NEAR(b.tension, m.tension, 1e-8);
  }
  EXPECT_EQ(k, back->size());
  EXPECT_EQ(write_waters_muscles(*back), text);
}

TEST(WatersMuscles, ReadsHisLayout) {
  // Waters' own layout: his Left_ at negative x; names and positions are kept as written.
  const std::string text =
      "2\nLeft_Zygomatic_Major\n-0.5 0.2 0.3\n-0.2 -0.3 0.6\n0.4 0.8 30.0 1.0\n"
      "Right_Zygomatic_Major\n0.5 0.2 0.3\n0.2 -0.3 0.6\n0.4 0.8 30.0 1.0\n";
  auto s = parse_waters_muscles(text, "f");
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  ASSERT_EQ(s->size(), 2u);
  EXPECT_EQ(s->muscles[0].name, "Left_Zygomatic_Major");
  EXPECT_EQ(s->muscles[0].attachment[0], -0.5);
  EXPECT_EQ(s->muscles[0].insertion[2], 0.6);
  EXPECT_EQ(s->muscles[0].falloff_start, 0.4);
  EXPECT_EQ(s->muscles[0].falloff_finish, 0.8);
  EXPECT_EQ(s->muscles[0].zone_angle_deg, 30);
}

TEST(WatersMuscles, BadFiles) {
  const std::string ok_head = "1\nM\n0 0 0\n1 0 0\n";
  expect_error(parse_waters_muscles("", "f"), 1, 1, "number of muscles");
  expect_error(parse_waters_muscles("two\n", "f"), 1, 1, "number of muscles");
  expect_error(parse_waters_muscles(ok_head + "0.5 1 0 1\n", "f"), 5, 7, "zone angle");
  expect_error(parse_waters_muscles(ok_head + "0.5 1 180 1\n", "f"), 5, 7, "zone angle");
  expect_error(parse_waters_muscles(ok_head + "1 0.5 30 1\n", "f"), 5, 1, "fall-off start");
  expect_error(parse_waters_muscles(ok_head + "1 1 30 1\n", "f"), 5, 1, "fall-off start");
  expect_error(parse_waters_muscles(ok_head + "0.5 1 30 -1\n", "f"), 5, 10, "tension");
  expect_error(parse_waters_muscles(ok_head + "0.5 1 nan 1\n", "f"), 5, 7, "finite number");
  expect_error(parse_waters_muscles("1\nM\n0 0 0\n0 0 0\n0.5 1 30 1\n", "f"), 3, 1,
               "attachment equals");
  expect_error(parse_waters_muscles("1\nM\n0 0\n", "f"), 3, 1, "head");
  expect_error(parse_waters_muscles("2\nM\n0 0 0\n1 0 0\n0.5 1 30 1\n", "f"), 6, 1, "ends early");
  expect_error(parse_waters_muscles(ok_head + "0.5 1 30 1\nextra\n", "f"), 6, 1, "more lines");
}

TEST(WatersExpressions, RoundTripAndLayout) {
  const MuscleSet& set = proc().set;
  const MuscleExpressions& e = builtin_expressions();
  const std::string text = write_waters_expressions(e);
  auto back = parse_waters_expressions(text, set, "f");
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  ASSERT_EQ(back->expressions.size(), e.expressions.size());
  for (size_t i = 0; i < e.expressions.size(); ++i) {
    EXPECT_EQ(back->expressions[i].name, e.expressions[i].name);
    EXPECT_EQ(back->expressions[i].activations, e.expressions[i].activations);
  }
  // Several pairs to a line, tabs and spaces.
  auto s = parse_waters_expressions(
      "1\nsmirk\nLeft_Zygomatic_Major 1.1\tRight_Risorius  0.2\nJaw 0.1\n", set, "f");
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  ASSERT_EQ(s->expressions[0].activations.size(), 3u);
  EXPECT_EQ(s->expressions[0].activations[1].first, "Right_Risorius");
  EXPECT_EQ(s->expressions[0].activations[2].second, 0.1);
}

TEST(WatersExpressions, BadFiles) {
  const MuscleSet& set = proc().set;
  expect_error(parse_waters_expressions("1\nx\nNo_Such_Muscle 1\n", set, "f"), 3, 1,
               "unknown muscle");
  expect_error(parse_waters_expressions("1\nx\nJaw nan\n", set, "f"), 3, 5, "NaN");
  expect_error(parse_waters_expressions("1\nx\nJaw -0.5\n", set, "f"), 3, 5, "negative");
  expect_error(parse_waters_expressions("1\nx\nJaw 1 Left_Mentalis\n", set, "f"), 3, 7,
               "odd number");
  expect_error(parse_waters_expressions("2\nx\nJaw 1\n", set, "f"), 4, 1, "count says 2");
  expect_error(parse_waters_expressions("1\nJaw 1\n", set, "f"), 2, 1, "name line");
}

TEST(MuscleSetJson, OverridesAndExtends) {
  const MuscleFace& p = proc();
  const std::string text = R"({"muscles": [
    {"name": "Left_Zygomatic_Major", "tension": 1.5, "lip": "both"},
    {"name": "Left_Mentalis", "remove": true},
    {"name": "Left_Risorius", "lip": "lower"},
    {"name": "My_Muscle", "attachment": {"feature_point": "5.3", "offset_fapu": [0.1, 0, -0.2]},
     "insertion": {"feature_point": "8.3"}, "zone_angle": 25},
    {"name": "Lips2", "kind": "sphincter", "centre": {"feature_point": "8.1", "offset": [0, -0.01, 0]},
     "semi_axes": [0.03, 0.02, 0.02], "purse": 0.004}]})";
  auto s = parse_muscle_set_json(text, p.set, p.face, "f");
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ(s->muscles[static_cast<size_t>(s->find("Left_Zygomatic_Major"))].tension, 1.5);
  // The default set's lip muscles act on their own lip; "lip" overrides it.
  EXPECT_EQ(p.set.muscles[static_cast<size_t>(p.set.find("Left_Zygomatic_Major"))].lip,
            MuscleLip::kUpper);
  EXPECT_EQ(s->muscles[static_cast<size_t>(s->find("Left_Zygomatic_Major"))].lip, MuscleLip::kBoth);
  EXPECT_EQ(s->muscles[static_cast<size_t>(s->find("Left_Risorius"))].lip, MuscleLip::kLower);
  EXPECT_LT(s->find("Left_Mentalis"), 0);
  const int mm = s->find("my_muscle");
  ASSERT_GE(mm, 0);
  const Muscle& m = s->muscles[static_cast<size_t>(mm)];
  EXPECT_EQ(m.insertion[0], p.face.feature_point("8.3")->position.x);
  EXPECT_NEAR(m.attachment[0],
              p.face.feature_point("5.3")->position.x + 0.1 * p.face.fapus.es * 1024, 1e-12);
  EXPECT_EQ(m.zone_angle_deg, 25);
  const int lips = s->find("Lips2");
  ASSERT_GE(lips, 0);
  EXPECT_EQ(s->muscles[static_cast<size_t>(lips)].kind, MuscleKind::kSphincter);
}

TEST(MuscleSetJson, BadFiles) {
  const MuscleFace& p = proc();
  expect_error(parse_muscle_set_json("{\"muscles\": [\n  {\"name\": }]}", p.set, p.face, "f"), 2,
               12, "invalid JSON");
  expect_error(parse_muscle_set_json(
                   "{\"muscles\": [\n {\"name\": \"Left_Risorius\", \"zone_angle\": 200}]}", p.set,
                   p.face, "f"),
               2, 11, "zone angle");
  expect_error(parse_muscle_set_json("{\"muscles\": [\n {\"name\": \"Jaw\", \"tension\": -1}]}",
                                     p.set, p.face, "f"),
               2, 11, "tension");
  expect_error(parse_muscle_set_json(
                   "{\"muscles\": [\n {\"name\": \"Left_Risorius\", \"falloff_start\": 1e9}]}",
                   p.set, p.face, "f"),
               2, 11, "Rs < Rf");
  expect_error(
      parse_muscle_set_json(
          "{\"muscles\": [\n {\"name\": \"N\", \"attachment\": [0,0,0], \"insertion\": [0,0,0]}]}",
          p.set, p.face, "f"),
      2, 11, "attachment equals");
  expect_error(
      parse_muscle_set_json(
          "{\"muscles\": [\n {\"name\": \"N\", \"attachment\": {\"feature_point\": \"99.1\"}, "
          "\"insertion\": [0,0,0]}]}",
          p.set, p.face, "f"),
      2, 16, "feature point");
  expect_error(parse_muscle_set_json(
                   "{\"muscles\": [\n {\"name\": \"Left_Risorius\", \"lip\": \"middle\"}]}", p.set,
                   p.face, "f"),
               2, 28, "lip must be");
  expect_error(parse_muscle_set_json("{\"muscles\": [\n {\"name\": \"Nope\", \"remove\": true}]}",
                                     p.set, p.face, "f"),
               2, 11, "cannot remove");
}

TEST(MuscleExpressionsJson, ReadsAndRejects) {
  const MuscleSet& set = proc().set;
  auto e = parse_muscle_expressions_json(
      R"({"expressions": {"smirk": {"Left_Zygomatic_Major": 1.2, "jaw": 0.1}}})", set, "f");
  ASSERT_TRUE(e.ok()) << e.error().to_string();
  EXPECT_EQ(e->expressions[0].activations.size(), 2u);
  expect_error(
      parse_muscle_expressions_json("{\"expressions\": {\"smirk\":\n {\"Nope\": 1}}}", set, "f"), 2,
      3, "unknown muscle");
  expect_error(
      parse_muscle_expressions_json("{\"expressions\": {\"smirk\":\n {\"Jaw\": -1}}}", set, "f"), 2,
      3, "negative");
  expect_error(
      parse_muscle_expressions_json("{\"expressions\": {\"smirk\":\n {\"Jaw\": 4}}}", set, "f"), 2,
      3, "limit");
}

TEST(MuscleAnimation, CsvInterpolatesKeyframes) {
  const MuscleSet& set = proc().set;
  auto a = parse_muscle_animation_csv("time,Happiness,jaw\n0,0,0\n# comment\n1,1,0.5\n2, 0 ,0\n",
                                      set, builtin_expressions(), 25, "f");
  ASSERT_TRUE(a.ok()) << a.error().to_string();
  std::vector<double> c(set.size());
  const size_t zm = static_cast<size_t>(set.find("Left_Zygomatic_Major"));
  const size_t jaw = static_cast<size_t>(set.find("Jaw"));
  a->sample(0.5, c);
  EXPECT_NEAR(c[zm], 0.5, 1e-12);
  EXPECT_NEAR(c[jaw], 0.25 + 0.5 * 0.08, 1e-12);  // the column plus happiness' own jaw
  a->sample(-1, c);
  EXPECT_EQ(c[zm], 0);
  a->sample(1.5, c);
  EXPECT_NEAR(c[zm], 0.5, 1e-12);
  a->sample(9, c);
  EXPECT_EQ(c[zm], 0);
  EXPECT_EQ(a->last_time(), 2);
  auto f =
      parse_muscle_animation_csv("frame,Jaw\n0,0\n25,1\n", set, builtin_expressions(), 25, "f");
  ASSERT_TRUE(f.ok());
  f->sample(0.5, c);
  EXPECT_NEAR(c[jaw], 0.5, 1e-12);
}

TEST(MuscleAnimation, CsvBadFiles) {
  const MuscleSet& set = proc().set;
  const auto& ex = builtin_expressions();
  expect_error(parse_muscle_animation_csv("t,Jaw\n", set, ex, 25, "f"), 1, 1, "'time'");
  expect_error(parse_muscle_animation_csv("time,Jaw,Nope\n", set, ex, 25, "f"), 1, 10,
               "unknown muscle or expression");
  expect_error(parse_muscle_animation_csv("time,Jaw\n0,nan\n", set, ex, 25, "f"), 2, 3, "NaN");
  expect_error(parse_muscle_animation_csv("time,Jaw\n0,-1\n", set, ex, 25, "f"), 2, 3, "negative");
  expect_error(parse_muscle_animation_csv("time,Jaw\n0,1\n0,1\n", set, ex, 25, "f"), 3, 1,
               "increase");
  expect_error(parse_muscle_animation_csv("time,Jaw\n0,1,2\n", set, ex, 25, "f"), 2, 5,
               "expected 2 values");
  expect_error(parse_muscle_animation_csv("time,Jaw\n", set, ex, 25, "f"), 2, 1, "no keyframe");
}

TEST(MuscleAnimation, JsonKeyframes) {
  const MuscleSet& set = proc().set;
  auto a = parse_muscle_animation_json(
      R"({"fps": 10, "keyframes": [{"frame": 0, "Jaw": 0, "surprise": 0}, {"frame": 10, "surprise": 1},
          {"frame": 20, "Jaw": 1, "surprise": 0}]})",
      set, builtin_expressions(), 25, "f");
  ASSERT_TRUE(a.ok()) << a.error().to_string();
  std::vector<double> c(set.size());
  const size_t jaw = static_cast<size_t>(set.find("Jaw"));
  const size_t fi = static_cast<size_t>(set.find("Left_Frontalis_Inner"));
  a->sample(1.0, c);  // Jaw interpolated across the keyframe without it: 0.5, plus surprise's 0.6
  EXPECT_NEAR(c[jaw], 0.5 + 0.6, 1e-12);
  EXPECT_NEAR(c[fi], 1.0, 1e-12);
  expect_error(parse_muscle_animation_json("{\"keyframes\": [\n {\"time\": 0, \"Nope\": 1}]}", set,
                                           builtin_expressions(), 25, "f"),
               2, 14, "unknown muscle");
  expect_error(parse_muscle_animation_json("{\"keyframes\": [\n {\"time\": 0, \"Jaw\": -1}]}", set,
                                           builtin_expressions(), 25, "f"),
               2, 14, "negative");
}

TEST(NamedActivation, CaseInsensitiveWithWeight) {
  const MuscleSet& set = proc().set;
  std::vector<double> c(set.size());
  ASSERT_TRUE(add_named_activation("HAPPINESS:0.5", set, builtin_expressions(), c).ok());
  EXPECT_NEAR(c[static_cast<size_t>(set.find("Left_Zygomatic_Major"))], 0.5, 1e-12);
  ASSERT_TRUE(add_named_activation("left_risorius", set, builtin_expressions(), c).ok());
  EXPECT_FALSE(add_named_activation("glee:1", set, builtin_expressions(), c).ok());
  EXPECT_FALSE(add_named_activation("happiness:x", set, builtin_expressions(), c).ok());
  EXPECT_FALSE(add_named_activation("happiness:-1", set, builtin_expressions(), c).ok());
}

// The loaders' size limit is checked before reading, and a file that is not regular (a
// FIFO here, /dev/zero for a user) is refused without being opened: both errors name it.
TEST(MuscleFiles, SizeLimitAndNonRegularFilesAreCheckedBeforeReading) {
  const MuscleFace& p = proc();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("m4face_muscle_limit_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string big = (dir / "big.txt").string(), fifo = (dir / "fifo.txt").string();
  std::ofstream(big) << write_waters_muscles(p.set);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto size = std::filesystem::file_size(big);
  ASSERT_GT(size, 100u);

  auto set = load_muscle_set(big, p.set, p.face, 100);
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(set.error().where.file, big);
  // The one wording of base/read_file.h's check, shared with the face's files.
  EXPECT_EQ(set.error().message,
            std::to_string(size) + " bytes, more than the muscle file limit of 100 bytes");
  EXPECT_TRUE(load_muscle_set(big, p.set, p.face, size).ok());

  auto ex = load_muscle_expressions(big, p.set, 100);
  ASSERT_FALSE(ex.ok());
  EXPECT_EQ(ex.error().kind, ErrorKind::kLimitExceeded);
  auto anim = load_muscle_animation(big, p.set, builtin_expressions(), 25, 100);
  ASSERT_FALSE(anim.ok());
  EXPECT_EQ(anim.error().kind, ErrorKind::kLimitExceeded);

  // No writer ever opens the FIFO: a loader that opened it would block here forever.
  auto fs = load_muscle_set(fifo, p.set, p.face);
  ASSERT_FALSE(fs.ok());
  EXPECT_EQ(fs.error().kind, ErrorKind::kIo);
  EXPECT_EQ(fs.error().where.file, fifo);
  EXPECT_NE(fs.error().message.find("not a regular file"), std::string::npos);
  EXPECT_FALSE(load_muscle_expressions(fifo, p.set).ok());
  EXPECT_FALSE(load_muscle_animation(fifo, p.set, builtin_expressions(), 25).ok());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace m4face::drive
