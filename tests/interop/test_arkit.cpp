// ARKit captures: the CSV and JSON readers, the mapping and its inverse, the stream.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "m4face/codec/fap_text.h"
#include "m4face/interop/arkit.h"
#include "m4face/interop/capture_stream.h"

namespace {

using namespace m4face;
using namespace m4face::interop;

std::string header() {
  std::string h = "Timecode,BlendShapeCount";
  for (auto n : arkit_shape_names()) (h += ',') += n;
  for (auto n : arkit_rotation_names()) (h += ',') += n;
  return h + "\n";
}

int shape(std::string_view n) {
  return *arkit_channel(n);
}

TEST(ArkitNames, FiftyTwoShapesAndNineRotations) {
  EXPECT_EQ(arkit_shape_names().size(), 52u);
  EXPECT_EQ(shape("EyeBlinkLeft"), 0);
  EXPECT_EQ(shape("eyeBlinkLeft"), 0);  // ARKit's own camelCase
  EXPECT_EQ(shape("TongueOut"), 51);
  EXPECT_EQ(shape("HeadYaw"), 52);
  EXPECT_FALSE(arkit_channel("Blink"));
}

TEST(ArkitMapping, LeftIsTheFacesOwnLeftAndRightRowsMirrorIt) {
  const ArkitMapping m = ArkitMapping::standard();
  // EyeBlinkLeft closes the left upper lid (FAP 19), not the right (20).
  EXPECT_GT(m.shape(shape("EyeBlinkLeft"))[18], 500);
  EXPECT_EQ(m.shape(shape("EyeBlinkLeft"))[19], 0);
  EXPECT_GT(m.shape(shape("EyeBlinkRight"))[19], 500);
  // Smile: the left corner rises (FAP 12 up) and goes out (FAP 6 positive left).
  EXPECT_GT(m.shape(shape("MouthSmileLeft"))[11], 0);
  EXPECT_GT(m.shape(shape("MouthSmileLeft"))[5], 0);
  EXPECT_GT(m.shape(shape("MouthSmileRight"))[12], 0);
  EXPECT_GT(m.shape(shape("MouthSmileRight"))[6], 0);  // FAP 7 positive right = outward
  // Gaze in: the left eye turns to the face's right (FAP 23 < 0), the right eye to its
  // left (FAP 24 > 0).
  EXPECT_LT(m.shape(shape("EyeLookInLeft"))[22], 0);
  EXPECT_GT(m.shape(shape("EyeLookInRight"))[23], 0);
  // JawLeft moves the jaw to the face's left: shift_jaw (positive right) negative.
  EXPECT_LT(m.shape(shape("JawLeft"))[14], 0);
  EXPECT_GT(m.shape(shape("JawRight"))[14], 0);
  // Every shape moves something; every right row mirrors its left row's size.
  for (int s = 0; s < kNumArkitShapes; ++s) {
    double sum = 0;
    for (double v : m.shape(s)) sum += std::fabs(v);
    EXPECT_GT(sum, 0) << arkit_shape_names()[static_cast<size_t>(s)];
  }
  const auto& names = arkit_shape_names();
  for (int s = 0; s < kNumArkitShapes; ++s) {
    std::string n(names[static_cast<size_t>(s)]);
    const size_t at = n.rfind("Left");
    if (at == std::string::npos || at + 4 != n.size()) continue;
    const int r = shape(n.substr(0, at) + "Right");
    double a = 0, b = 0;
    for (double v : m.shape(s)) a += std::fabs(v);
    for (double v : m.shape(r)) b += std::fabs(v);
    EXPECT_DOUBLE_EQ(a, b) << n;
  }
}

TEST(ArkitCsv, ReadsLiveLinkFaceRowsAndTimecodes) {
  std::string text = header();
  for (int k = 0; k < 90; ++k) {
    const int f = k % 60, sec = 10 + k / 60;
    text +=
        "17:52:" + std::to_string(sec) + ":" + (f < 10 ? "0" : "") + std::to_string(f) + ".250,61";
    for (int s = 0; s < kNumArkitShapes; ++s) text += s == 17 ? ",0.5" : ",0";
    for (int r = 0; r < kNumArkitRotations; ++r) text += r == 0 ? ",0.1" : ",0";
    text += "\n";
  }
  auto cap = parse_arkit_csv(text, "c.csv");
  ASSERT_TRUE(cap.ok()) << cap.error().to_string();
  EXPECT_EQ(cap->fps, 60);  // frame fields up to 59
  ASSERT_EQ(cap->frames.size(), 90u);
  EXPECT_NEAR(cap->frames[1].time_s, 1.0 / 60, 1e-9);
  EXPECT_NEAR(cap->frames[89].time_s, 89.0 / 60, 1e-9);
  EXPECT_FLOAT_EQ(cap->frames[5].weights[17], 0.5f);
  EXPECT_FLOAT_EQ(cap->frames[5].rotations[0], 0.1f);
  EXPECT_TRUE(cap->has_head_rotations);
  EXPECT_TRUE(cap->has_eye_rotations);
}

TEST(ArkitCsv, InfersThirtyFps) {
  std::string text = "Timecode,BlendShapeCount,JawOpen\n";
  for (int k = 0; k < 45; ++k)
    text += "00:00:0" + std::to_string(k / 30) + ":" + std::to_string(k % 30) + ",1,0.2\n";
  auto cap = parse_arkit_csv(text, "c.csv");
  ASSERT_TRUE(cap.ok()) << cap.error().to_string();
  EXPECT_EQ(cap->fps, 30);
  EXPECT_NEAR(cap->frames.back().time_s, 44.0 / 30, 1e-9);
}

TEST(ArkitCsv, UnknownColumnsAreWarningsAndColumnsGoInAnyOrder) {
  std::vector<std::string> warnings;
  CaptureReadSettings s;
  s.warn = [&](const std::string& w) { warnings.push_back(w); };
  const std::string text = "JawOpen,Timecode,Sparkle\n0.3,0.0,1\n0.4,0.5,2\n";
  auto cap = parse_arkit_csv(text, "c.csv", s);
  ASSERT_TRUE(cap.ok()) << cap.error().to_string();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("c.csv:1:18: unknown column \"Sparkle\""), std::string::npos)
      << warnings[0];
  EXPECT_FLOAT_EQ(cap->frames[1].weights[17], 0.4f);
  EXPECT_EQ(cap->fps, 2);  // plain seconds, 0.5 s apart
}

TEST(ArkitCsv, MalformedNumbersAreErrorsWithLineAndColumn) {
  const std::string text =
      "Timecode,BlendShapeCount,JawOpen,EyeBlinkLeft\n"
      "00:00:00:00.000,2,0.1,0.2\n"
      "00:00:00:01.000,2,0.1,0.2x\n";
  auto cap = parse_arkit_csv(text, "bad.csv");
  ASSERT_FALSE(cap.ok());
  EXPECT_EQ(cap.error().kind, ErrorKind::kSyntax);
  EXPECT_EQ(cap.error().where.line, 3);
  EXPECT_EQ(cap.error().where.column, 23);
  EXPECT_NE(cap.error().to_string().find(
                "bad.csv:3:23: expected a number for EyeBlinkLeft, found \"0.2x\""),
            std::string::npos)
      << cap.error().to_string();
  // nan and inf are not numbers here.
  auto nan = parse_arkit_csv("Timecode,JawOpen\n0,nan\n", "n.csv");
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().where.column, 3);
  auto tc = parse_arkit_csv("Timecode,JawOpen\n00:61:00:00,0\n", "t.csv");
  ASSERT_FALSE(tc.ok());
  EXPECT_EQ(tc.error().where.line, 2);
  EXPECT_EQ(tc.error().where.column, 1);
  auto wide = parse_arkit_csv("Timecode,JawOpen\n0,0.1,0.2\n", "w.csv");
  ASSERT_FALSE(wide.ok());
  EXPECT_EQ(wide.error().where.column, 7);
  auto nohdr = parse_arkit_csv("JawOpen\n0.1\n", "h.csv");
  ASSERT_FALSE(nohdr.ok());
  EXPECT_EQ(nohdr.error().kind, ErrorKind::kBadHeader);
  auto back = parse_arkit_csv("Timecode,JawOpen\n1.0,0\n0.5,0\n", "b.csv");
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.error().kind, ErrorKind::kInvalid);
}

TEST(ArkitJson, ReadsFramesAndReportsItems) {
  std::vector<std::string> warnings;
  CaptureReadSettings s;
  s.warn = [&](const std::string& w) { warnings.push_back(w); };
  auto cap = parse_arkit_json(
      R"({"fps": 30, "frames": [{"weights": {"jawOpen": 0.5, "HeadYaw": 0.2, "Wink": 1}},
                                {"time": 0.1, "weights": {"JawOpen": 0.25}}]})",
      "c.json", s);
  ASSERT_TRUE(cap.ok()) << cap.error().to_string();
  EXPECT_EQ(cap->fps, 30);
  ASSERT_EQ(cap->frames.size(), 2u);
  EXPECT_FLOAT_EQ(cap->frames[0].weights[17], 0.5f);
  EXPECT_FLOAT_EQ(cap->frames[0].rotations[0], 0.2f);
  EXPECT_NEAR(cap->frames[1].time_s, 0.1, 1e-12);
  EXPECT_EQ(warnings.size(), 1u);
  auto bad = parse_arkit_json(R"({"frames": [{"weights": {"JawOpen": "x"}}]})", "b.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "b.json: frames[0].weights.JawOpen: expected a number");
  auto syntax =
      parse_arkit_json("{\"frames\": [\n  {\"weights\": {\"JawOpen\": 0.5,}}]}", "s.json");
  ASSERT_FALSE(syntax.ok());
  EXPECT_EQ(syntax.error().where.line, 2);
}

TEST(ArkitSniff, TellsCapturesFromFapStreams) {
  EXPECT_EQ(sniff_capture("Timecode,BlendShapeCount,EyeBlinkLeft\n"), CaptureFormat::kCsv);
  EXPECT_EQ(sniff_capture("  {\"frames\": []}"), CaptureFormat::kJson);
  EXPECT_EQ(sniff_capture("2.1 test 25 10\n0 0 1\n"), CaptureFormat::kNone);
  EXPECT_EQ(sniff_capture("# comment\n2.1 x 25 1\n"), CaptureFormat::kNone);
  EXPECT_EQ(sniff_capture(std::string("\0\0\1\xba", 4)), CaptureFormat::kNone);
}

TEST(ArkitMapping, ToFapSumsTheShapesAndMapsRotations) {
  const ArkitMapping m = ArkitMapping::standard();
  ArkitFrame f;
  f.weights[static_cast<size_t>(shape("JawOpen"))] = 0.5f;
  f.weights[static_cast<size_t>(shape("EyeLookOutLeft"))] = 1.0f;
  f.rotations[0] = 0.1f;  // HeadYaw, radians
  codec::FapFrame out;
  m.to_fap(f, false, out);
  EXPECT_EQ(out.get(3), 500);
  EXPECT_EQ(out.get(23), 44000);
  EXPECT_EQ(out.get(49), 10000);
  EXPECT_TRUE(out.has(5));  // every used FAP is present
  EXPECT_FALSE(out.has(1));
  // With eye columns, a non-zero eye column replaces the look shapes' gaze.
  f.rotations[3] = -0.2f;  // LeftEyeYaw
  m.to_fap(f, true, out);
  EXPECT_EQ(out.get(23), -20000);
}

TEST(ArkitMapping, OverridesReplaceRowsAndRejectUnknowns) {
  auto m = ArkitMapping::parse_overrides(
      R"({"shapes": {"JawOpen": {"open_jaw": 800, "5": -10}}, "rotations": {"HeadYaw": {"scale": -57295.8}}})",
      "o.json", ArkitMapping::standard());
  ASSERT_TRUE(m.ok()) << m.error().to_string();
  EXPECT_EQ(m->shape(shape("JawOpen"))[2], 800);
  EXPECT_EQ(m->shape(shape("JawOpen"))[4], -10);
  EXPECT_EQ(m->rotation(0).fap, 49);
  EXPECT_EQ(m->rotation(0).scale, -57295.8);
  auto bad = ArkitMapping::parse_overrides(R"({"shapes": {"Smile": {}}})", "o.json",
                                           ArkitMapping::standard());
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where.item, "shapes.Smile");
  auto badfap = ArkitMapping::parse_overrides(R"({"shapes": {"JawOpen": {"viseme": 1}}})", "o.json",
                                              ArkitMapping::standard());
  ASSERT_FALSE(badfap.ok());
}

// CSV -> FAP -> CSV. The 52 shapes act on fewer FAPs than they are, region by region
// (the left eye's blink, look up, look down and squint all move FAPs 19, 21 and 25;
// MouthLeft and MouthRight are exact opposites), so FAP frames do not determine the
// weights in general. What the round trip keeps:
// - the FAPs: weights fitted to a frame's FAPs give back those FAPs within 2 FAP units
//   (200 AU, 0.11 degrees, for angles), whatever the weights were;
// - the weights themselves, within 0.05, for frames with at most one shape active per
//   region (one eye shape per eye, one jaw shape, one mouth shape, one brow shape, one of
//   the cheek, nose and tongue shapes): there non-negativity leaves one exact solution,
//   and the FAPs' rounding to integers moves the fit by up to about 0.03 along the
//   nearly cancelling combinations (smile + frown against dimple + cheek squint).
// Rotations come back within 1e-4 rad (1e-5 per AU, and the CSV's 6 decimals).
ArkitCapture random_capture(bool sparse, unsigned seed) {
  const std::vector<std::vector<std::string>> groups = {
      {"EyeBlinkLeft", "EyeLookDownLeft", "EyeLookInLeft", "EyeLookOutLeft", "EyeLookUpLeft",
       "EyeSquintLeft", "EyeWideLeft"},
      {"EyeBlinkRight", "EyeLookDownRight", "EyeLookInRight", "EyeLookOutRight", "EyeLookUpRight",
       "EyeSquintRight", "EyeWideRight"},
      {"JawForward", "JawRight", "JawLeft", "JawOpen"},
      {"MouthClose",          "MouthFunnel",      "MouthPucker",      "MouthRight",
       "MouthLeft",           "MouthSmileLeft",   "MouthSmileRight",  "MouthFrownLeft",
       "MouthFrownRight",     "MouthDimpleLeft",  "MouthDimpleRight", "MouthStretchLeft",
       "MouthStretchRight",   "MouthRollLower",   "MouthRollUpper",   "MouthShrugLower",
       "MouthShrugUpper",     "MouthPressLeft",   "MouthPressRight",  "MouthLowerDownLeft",
       "MouthLowerDownRight", "MouthUpperUpLeft", "MouthUpperUpRight"},
      {"BrowDownLeft", "BrowDownRight", "BrowInnerUp", "BrowOuterUpLeft", "BrowOuterUpRight"},
      {"CheekPuff", "CheekSquintLeft", "CheekSquintRight", "NoseSneerLeft", "NoseSneerRight",
       "TongueOut"},
  };
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  ArkitCapture cap;
  cap.fps = 60;
  for (int k = 0; k < 150; ++k) {
    ArkitFrame f;
    f.time_s = k / 60.0;
    if (sparse) {
      for (const auto& g : groups)
        if (u(rng) < 0.7f)
          f.weights[static_cast<size_t>(shape(g[rng() % g.size()]))] = 0.1f + 0.9f * u(rng);
    } else {
      for (float& w : f.weights) w = u(rng) < 0.5f ? u(rng) : 0.0f;
    }
    for (int r = 0; r < 3; ++r) f.rotations[static_cast<size_t>(r)] = 0.3f * (u(rng) - 0.5f);
    cap.frames.push_back(f);
  }
  return cap;
}

void round_trip(const ArkitCapture& cap, bool weights_back) {
  const ArkitMapping m = ArkitMapping::standard();
  const std::string csv = write_arkit_csv(cap);
  auto back = parse_arkit_csv(csv, "rt.csv");
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  ASSERT_EQ(back->frames.size(), cap.frames.size());
  EXPECT_EQ(back->fps, 60);
  auto stream = capture_stream(*back, m, "rt.csv");
  // Through the .fap text format.
  std::string fap = codec::fap_text_header(stream->info(), static_cast<int64_t>(cap.frames.size()));
  codec::FapFrame fr;
  size_t n = 0;
  while (stream->next(fr).value()) {
    ASSERT_TRUE(codec::append_fap_text_frame(fr, fap).ok());
    ++n;
  }
  ASSERT_EQ(n, cap.frames.size());
  auto text = codec::open_fap_text_memory(fap, "rt.fap");
  ASSERT_TRUE(text.ok()) << text.error().to_string();
  double worst_w = 0, worst_r = 0, worst_fap = 0;
  std::string worst_name;
  for (size_t k = 0; k < n; ++k) {
    codec::FapFrame g;
    ASSERT_TRUE((*text)->next(g).value());
    EXPECT_NEAR(g.time_s, cap.frames[k].time_s, 1e-9);  // timing preserved
    ArkitFrame a;
    m.to_arkit(g, a);
    for (size_t s = 0; s < kNumArkitShapes; ++s) {
      const double d = std::fabs(a.weights[s] - cap.frames[k].weights[s]);
      if (d > worst_w) {
        worst_w = d;
        worst_name = std::string(arkit_shape_names()[s]) + " frame " + std::to_string(k);
      }
    }
    for (size_t r = 0; r < 3; ++r)
      worst_r = std::max(
          worst_r, static_cast<double>(std::fabs(a.rotations[r] - cap.frames[k].rotations[r])));
    codec::FapFrame again;
    m.to_fap(a, true, again);
    for (int f = 3; f <= fapu::kNumFaps; ++f) {
      // Angles in units of 100 AU (1e-3 rad, 0.06 degrees), distances in FAP units.
      const double unit = fapu::fap(f).unit == fapu::Unit::kAU ? 100 : 1;
      worst_fap =
          std::max(worst_fap, std::fabs(static_cast<double>(again.get(f) - g.get(f))) / unit);
    }
  }
  EXPECT_LE(worst_fap, 2);
  if (weights_back) {
    EXPECT_LT(worst_w, 0.05) << worst_name;
  }
  EXPECT_LT(worst_r, 1e-4);
}

TEST(ArkitRoundTrip, SparseCapturesComeBackWeightForWeight) {
  round_trip(random_capture(true, 7), true);
}
TEST(ArkitRoundTrip, DenseCapturesComeBackFapForFap) {
  round_trip(random_capture(false, 11), false);
}

TEST(ArkitStream, DropsRowsCloserThanAFrame) {
  ArkitCapture cap;
  cap.fps = 30;
  for (double t : {0.0, 0.01, 1.0 / 30, 2.0 / 30}) {
    ArkitFrame f;
    f.time_s = t;
    cap.frames.push_back(f);
  }
  auto s = capture_stream(cap, ArkitMapping::standard(), "c");
  codec::FapFrame fr;
  std::vector<int64_t> numbers;
  while (s->next(fr).value()) numbers.push_back(fr.frame_number);
  EXPECT_EQ(numbers, (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(s->warnings().size(), 1u);
  EXPECT_EQ(s->info().fps, 30);
}

// The readers' size limits, checked before reading (issue 17): a mapping file past its limit
// is refused unread with the file and the limit named, /dev/zero is refused without a
// read, and a capture on stdin stops at the limit instead of being read to its end.
std::string scratch_file(const std::string& name, const std::string& text) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("arkit_limits_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(ArkitLimits, MappingFilePastTheLimitIsRefusedNamingFileAndLimit) {
  // Valid JSON (blanks are allowed anywhere), 5 MiB: past the 4 MiB default limit.
  const std::string path =
      scratch_file("padded.json", R"({"shapes": {"JawOpen": {"open_jaw": 800}}})" +
                                      std::string(size_t{5} << 20, ' '));
  auto m = ArkitMapping::load_overrides(path, ArkitMapping::standard());
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(m.error().where.file, path);
  EXPECT_NE(m.error().to_string().find(path + ": 5242922 bytes, more than the ARKit mapping limit "
                                              "of 4194304 bytes"),
            std::string::npos)
      << m.error().to_string();
  // The limit is a setting: the same file within a larger one loads.
  auto ok = ArkitMapping::load_overrides(path, ArkitMapping::standard(), uint64_t{8} << 20);
  ASSERT_TRUE(ok.ok()) << ok.error().to_string();
  EXPECT_EQ(ok->shape(shape("JawOpen"))[2], 800);

  auto zero = ArkitMapping::load_overrides("/dev/zero", ArkitMapping::standard());
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().to_string(), "/dev/zero: not a regular file or a pipe");
}

TEST(ArkitLimits, CaptureFilePastTheLimitIsRefusedBeforeReading) {
  const std::string path = scratch_file("big.csv", header() + std::string(4096, '\n'));
  CaptureReadSettings s;
  s.max_bytes = 1000;
  auto cap = read_capture(path, s);
  ASSERT_FALSE(cap.ok());
  EXPECT_EQ(cap.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_NE(cap.error().to_string().find(path + ": "), std::string::npos);
  EXPECT_NE(cap.error().message.find("more than the capture limit of 1000 bytes"),
            std::string::npos)
      << cap.error().to_string();
}

// stdin ("-") fed by a writer that would go on for 64 MiB: with a 1 MiB limit the reader
// stops at it, so the writer gets no further than the limit and the pipe's buffer.
TEST(ArkitLimits, CaptureOnStdinStopsAtTheLimit) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const auto old_pipe = std::signal(SIGPIPE, SIG_IGN);
  const int saved_stdin = dup(STDIN_FILENO);
  ASSERT_GE(saved_stdin, 0);
  ASSERT_EQ(dup2(fds[0], STDIN_FILENO), STDIN_FILENO);
  close(fds[0]);
  std::atomic<int64_t> written{0};
  std::thread writer([&] {
    std::string row = "00:00:00:00.000,61";
    for (int k = 0; k < 61; ++k) row += ",0";
    row += '\n';
    std::string block = header();
    while (block.size() < 65536) block += row;
    while (written < (int64_t{64} << 20)) {
      const ssize_t n = write(fds[1], block.data(), block.size());
      if (n <= 0) break;  // EPIPE once the reader is gone
      written += n;
    }
    close(fds[1]);
  });
  CaptureReadSettings s;
  s.max_bytes = int64_t{1} << 20;
  auto cap = read_capture("-", s);
  // The reader is gone: the writer's next write fails.
  dup2(saved_stdin, STDIN_FILENO);
  close(saved_stdin);
  writer.join();
  std::cin.clear();
  std::clearerr(stdin);
  std::signal(SIGPIPE, old_pipe);
  ASSERT_FALSE(cap.ok());
  EXPECT_EQ(cap.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(cap.error().to_string(), "-: more than the capture limit of 1048576 bytes");
  EXPECT_LT(written.load(), int64_t{8} << 20);
}

}  // namespace
