// `m4face check STREAM` as a user runs it: the summary, exit codes, --hash, --verify,
// --framecrc, --json, stdin, and the interop defaults of `m4face encode` as `check` sees
// them; every shared sample through check, as .fap and encoded to .fba.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Ran {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string mask(std::initializer_list<int> faps) {
  std::string s;
  for (int f = 1; f <= 68; ++f) {
    bool on = std::find(faps.begin(), faps.end(), f) != faps.end();
    s += on ? '1' : '0';
    s += f < 68 ? ' ' : '\n';
  }
  return s;
}

// 40 frames at 25 fps: symmetric eyelids (19 = 20), outer lip 51 = inner 4, jaw and head.
std::string symmetric_fap() {
  std::string s = "2.1 sym 25 40\n";
  for (int n = 0; n < 40; ++n) {
    const int lid = 30 * (n % 4), lip = 10 * (n % 5) - 20;
    s += mask({3, 4, 19, 20, 48, 51}) + std::to_string(n) + " " + std::to_string(40 * (n % 7)) +
         " " + std::to_string(lip) + " " + std::to_string(lid) + " " + std::to_string(lid) + " " +
         std::to_string(500 * (n % 3)) + " " + std::to_string(lip) + "\n";
  }
  return s;
}

class CliCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("m4face_check_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name, const std::string& bytes) {
    auto p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  Ran run(const std::string& args, const std::string& stdin_file = "") {
    const auto out = dir_ / "stdout", err = dir_ / "stderr";
    std::string cmd = std::string("'") + M4FACE_CLI_PATH + "' " + args + " >'" + out.string() +
                      "' 2>'" + err.string() + "'";
    if (!stdin_file.empty()) cmd = "cat '" + stdin_file + "' | " + cmd;
    Ran r;
    const int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  std::string md5_of(const std::string& file_path) {
    Ran r = run("check '" + file_path + "' --hash");
    const size_t at = r.out.find("MD5  ");
    return at == std::string::npos ? "" : r.out.substr(at + 5, 32);
  }
  fs::path dir_;
};

TEST_F(CliCheck, CleanStreamPassesWithASummary) {
  const std::string f = file("sym.fap", symmetric_fap());
  Ran r = run("check '" + f + "'");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("(stream): PASS"), std::string::npos) << r.out;
  for (const char* group : {"syntax", "FAP ranges", "high-level FAPs", "masks", "frame numbering",
                            "frame rate", "decoding"})
    EXPECT_NE(r.out.find(std::string("\n  ") + group + " "), std::string::npos) << group << r.out;
  EXPECT_NE(r.out.find("40 frames, 25 fps, MD5 of the frames "), std::string::npos) << r.out;
}

TEST_F(CliCheck, OutOfRangeValueFailsWithItsPlace) {
  const std::string f =
      file("bad.fap", "2.1 bad 25 2\n" + mask({14}) + "0 10\n" + mask({14}) + "1 601\n");
  Ran r = run("check '" + f + "'");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL fap.range: " + f + ":5:3: FAP 14 thrust_jaw"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("expected 600 MNS, measured 601 MNS"), std::string::npos) << r.out;
}

TEST_F(CliCheck, CorruptedFbaByteFailsWithByteAndBit) {
  const std::string fap = file("sym.fap", symmetric_fap());
  ASSERT_EQ(run("encode '" + fap + "' -o '" + path("s.fba") + "'").code, 0);
  std::string b = slurp(path("s.fba"));
  b[7] = static_cast<char>(static_cast<unsigned char>(b[7]) & 0x7F);  // group 1's marker bit
  const std::string bad = file("bad.fba", b);
  Ran r = run("check '" + bad + "'");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("(bitstream): FAIL"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL syntax.deviation: " + bad + ": byte 7 (bit 56): marker-bit"),
            std::string::npos)
      << r.out;
}

TEST_F(CliCheck, VerifyRightPassesWrongFailsMalformedIsUsage) {
  const std::string fap = file("sym.fap", symmetric_fap());
  ASSERT_EQ(run("encode '" + fap + "' -o '" + path("s.fba") + "' --quant 2").code, 0);
  const std::string md5 = md5_of(path("s.fba"));
  ASSERT_EQ(md5.size(), 32u);
  Ran right = run("check '" + path("s.fba") + "' --verify " + md5);
  EXPECT_EQ(right.code, 0) << right.out;
  EXPECT_NE(right.out.find("\n  hash "), std::string::npos) << right.out;
  std::string other = md5;
  other[0] = other[0] == '0' ? '1' : '0';
  Ran wrong = run("check '" + path("s.fba") + "' --verify " + other);
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.out.find("FAIL hash.verify"), std::string::npos) << wrong.out;
  EXPECT_NE(wrong.out.find("expected " + other + ", the frames hash to " + md5), std::string::npos)
      << wrong.out;
  Ran usage = run("check '" + path("s.fba") + "' --verify abc");
  EXPECT_EQ(usage.code, 2);
  EXPECT_NE(usage.err.find("not an MD5"), std::string::npos) << usage.err;
}

TEST_F(CliCheck, FramecrcIsStableAndMatchesALosslessEncoding) {
  const std::string fap = file("sym.fap", symmetric_fap());
  Ran a = run("check '" + fap + "' --framecrc");
  Ran b = run("check '" + fap + "' --framecrc");
  ASSERT_EQ(a.code, 0) << a.out;
  EXPECT_EQ(a.out, b.out);
  // One '#' line, then one line per frame, before the summary.
  std::vector<std::string> lines;
  size_t p = 0;
  while (p < a.out.size()) {
    const size_t e = a.out.find('\n', p);
    lines.push_back(a.out.substr(p, e - p));
    p = e + 1;
  }
  ASSERT_GT(lines.size(), 42u);
  EXPECT_EQ(lines[0].rfind("#framecrc", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("0,          0,          0,        1,      371, 0x", 0), 0u) << lines[1];
  EXPECT_EQ(lines[40].rfind("0,         39,", 0), 0u) << lines[40];
  EXPECT_EQ(lines[41].rfind("m4face check: ", 0), 0u) << lines[41];
  // fap_quant 0 and every FAP coded: the .fba decodes to the same frames, same CRCs.
  ASSERT_EQ(
      run("encode '" + fap + "' -o '" + path("l.fba") + "' --quant 0 --no-interpolated-pairs").code,
      0);
  Ran c = run("check '" + path("l.fba") + "' --framecrc");
  ASSERT_EQ(c.code, 0) << c.out;
  for (size_t k = 1; k <= 40; ++k)
    EXPECT_NE(c.out.find(lines[k] + "\n"), std::string::npos) << lines[k];
}

TEST_F(CliCheck, StdinAndJson) {
  const std::string fap = file("sym.fap", symmetric_fap());
  ASSERT_EQ(run("encode '" + fap + "' -o '" + path("s.fba") + "'").code, 0);
  const std::string md5 = md5_of(path("s.fba"));
  Ran r = run("check - --json --hash --framecrc", path("s.fba"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);  // only the JSON object on stdout
  EXPECT_EQ(j["subject"], "-");
  EXPECT_EQ(j["kind"], "bitstream");
  EXPECT_EQ(j["format"], "fba");
  EXPECT_EQ(j["md5"], md5);
  EXPECT_EQ(j["frames"], 40);
  ASSERT_EQ(j["framecrc"].size(), 40u);
  EXPECT_EQ(j["framecrc"][0]["frame"], 0);
  EXPECT_EQ(j["pass"], true);
  EXPECT_EQ(j["totals"]["failed"], 0);
  for (const auto& c : j["checks"]) {
    for (const char* key : {"id", "group", "item", "fap", "value", "expected", "measured",
                            "tolerance", "unit", "pass", "applicable", "location", "message"})
      EXPECT_TRUE(c.contains(key)) << key;
  }
}

TEST_F(CliCheck, DefaultEncodingIsPortableAndTheOptInFlagsAreReported) {
  const std::string fap = file("sym.fap", symmetric_fap());
  ASSERT_EQ(run("encode '" + fap + "' -o '" + path("d.fba") + "' --intra-every 10").code, 0);
  Ran d = run("check '" + path("d.fba") + "'");
  EXPECT_EQ(d.code, 0) << d.out;
  EXPECT_NE(d.out.find("\n  portability "), std::string::npos) << d.out;
  // No start code after the object's, and FAP 51 (outer lip = inner 4) coded.
  const std::string bytes = slurp(path("d.fba"));
  EXPECT_EQ(bytes.find(std::string("\x00\x00\x01\xBB", 4)), std::string::npos);

  Ran e = run("encode '" + fap + "' -o '" + path("o.fba") +
              "' --intra-every 10 --seek-points --interpolate-inner-outer");
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.err.find("warning: --interpolate-inner-outer"), std::string::npos) << e.err;
  EXPECT_NE(slurp(path("o.fba")).find(std::string("\x00\x00\x01\xBB", 4)), std::string::npos);
  EXPECT_LT(fs::file_size(path("o.fba")) - 15, fs::file_size(path("d.fba")));
  Ran o = run("check '" + path("o.fba") + "'");
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("FAIL portability.start_codes"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("FAIL portability.inner_outer: " + path("o.fba")), std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("FAP 51 lower_t_midlip_o"), std::string::npos) << o.out;
  // Both decode to the same values in m4face (the hashes differ: in o.fba the outer lip
  // group is sent with mask type 2, so its untransmitted FAPs come back "interpolate"
  // rather than absent; the .fap text cannot say that).
  EXPECT_NE(md5_of(path("o.fba")), md5_of(path("d.fba")));
  Ran od = run("decode '" + path("o.fba") + "' -o -");
  Ran dd = run("decode '" + path("d.fba") + "' -o -");
  ASSERT_EQ(od.code, 0);
  EXPECT_EQ(od.out, dd.out);
  // The two interpolation flags contradict each other.
  EXPECT_EQ(run("encode '" + fap + "' -o '" + path("x.fba") +
                "' --no-interpolated-pairs --interpolate-inner-outer")
                .code,
            2);
}

TEST_F(CliCheck, UnreadableInputAndUsage) {
  Ran missing = run("check '" + path("nope.fap") + "'");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("cannot open"), std::string::npos) << missing.err;
  Ran garbage = run("check '" + file("g.fap", "not a fap file\n") + "'");
  EXPECT_EQ(garbage.code, 1);
  EXPECT_NE(garbage.out.find("FAIL decode.complete"), std::string::npos) << garbage.out;
}

std::vector<fs::path> samples() {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(M4FACE_SHARED_DIR) / "samples";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".fap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST_F(CliCheck, EverySampleThroughCheck) {
  const auto files = samples();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  for (const auto& p : files) {
    const std::string name = p.parent_path().filename().string() + "/" + p.filename().string();
    Ran t = run("check '" + p.string() + "' --json");
    ASSERT_TRUE(t.code == 0 || t.code == 1) << name << t.err;
    nlohmann::json j = nlohmann::json::parse(t.out);
    EXPECT_EQ(t.code == 0, j["pass"].get<bool>()) << name;
    // Every line of these files but jag.fap's ends in a blank (strict syntax): they fail
    // "syntax" honestly; the vreng ones but jag pass everything else.
    const bool clean = name.rfind("vreng/", 0) == 0 && name != "vreng/jag.fap";
    EXPECT_EQ(t.code, 1) << name;
    for (const auto& c : j["checks"]) {
      if (c["id"] == "decode.complete") {
        EXPECT_TRUE(c["pass"].get<bool>()) << name;
      }
      if (clean && c["group"] != "syntax") {
        EXPECT_TRUE(c["pass"].get<bool>()) << name << ": " << c.dump();
      }
    }
    // Encoded by default: every bitstream check passes but those on the values it carries.
    const std::string fba = path("s.fba");
    ASSERT_EQ(run("encode '" + p.string() + "' -o '" + fba + "'").code, 0) << name;
    Ran b = run("check '" + fba + "' --json");
    nlohmann::json jb = nlohmann::json::parse(b.out);
    for (const auto& c : jb["checks"]) {
      const std::string group = c["group"];
      if (group == "FAP ranges") continue;
      EXPECT_TRUE(c["pass"].get<bool>()) << name << ": " << c.dump();
    }
    if (clean) {
      EXPECT_EQ(b.code, 0) << name;
    }
  }
}

}  // namespace
