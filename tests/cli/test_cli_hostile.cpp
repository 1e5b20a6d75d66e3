// `m4face info`, `encode` and `decode` tried as a hostile user would: inputs that can be
// read only once (FIFOs), outputs that are inputs, devices or links, stdout that cannot be
// written, bad option values, signals in the middle of a run, an empty stream's rate.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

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

std::string q(const std::string& s) {
  std::string r = "'";
  for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return r + "'";
}

std::string mask(std::initializer_list<int> faps) {
  std::string s;
  for (int f = 1; f <= 68; ++f) {
    bool on = false;
    for (int x : faps) on = on || x == f;
    s += on ? '1' : '0';
    s += f < 68 ? ' ' : '\n';
  }
  return s;
}

std::string talk(int frames = 4) {
  std::string s = "2.1 talk 25 " + std::to_string(frames) + "\n";
  for (int k = 0; k < frames; ++k)
    s += mask({3, 19}) + std::to_string(k) + " " + std::to_string(10 * k) + " -5\n";
  return s;
}

class CliHostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("m4face_hostile_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string file(const std::string& name, const std::string& bytes) {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // `m4face <args>` through the shell, stdout and stderr captured unless `args` redirects
  // them itself; `timeout 30` so that a hang is a failure, not a stuck test.
  Ran run(const std::string& args, bool capture_stdout = true) {
    const fs::path out = dir_ / ".stdout", err = dir_ / ".stderr";
    std::string cmd = "timeout 30 " + q(M4FACE_CLI_PATH) + " " + args;
    if (capture_stdout) cmd += " >" + q(out.string());
    cmd += " 2>" + q(err.string());
    Ran r;
    const int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }
  // A FIFO at `name` fed with `bytes` by a background writer (which gives up after 30 s).
  std::string fifo(const std::string& name, const std::string& bytes) {
    const std::string src = file(name + ".src", bytes);
    EXPECT_EQ(mkfifo(path(name).c_str(), 0600), 0);
    const std::string feed = "(timeout 30 cat " + q(src) + " >" + q(path(name)) + " &)";
    EXPECT_EQ(std::system(feed.c_str()), 0);
    return path(name);
  }
  fs::path dir_;
};

// A FIFO given by path is read once, as stdin is: info, decode and encode on .fap and .fba.
TEST_F(CliHostile, FifoInputsAreReadOnce) {
  const std::string fap = file("talk.fap", talk());
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("talk.fba"))).code, 0);
  const std::string fba = slurp(path("talk.fba"));

  Ran r = run("info " + q(fifo("a.fifo", talk())));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("frames:     4"), std::string::npos) << r.out;
  r = run("info " + q(fifo("b.fifo", fba)));
  EXPECT_EQ(r.code, 0) << r.err;  // timeout (124) before: the FBA was opened twice
  EXPECT_NE(r.out.find("format:     fba"), std::string::npos) << r.out;
  r = run("decode " + q(fifo("c.fifo", fba)) + " -o " + q(path("back.fap")));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(path("back.fap")).find("\n3 "), std::string::npos);
  r = run("encode " + q(fifo("d.fifo", talk())) + " -o " + q(path("again.fba")));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(path("again.fba")), fba);
}

// How many times `needle` occurs in `text`.
size_t count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// A report or a stream that does not reach stdout is a failure, with a message, said once
// (encode and decode said it twice: their own error, then main's check of stdout).
TEST_F(CliHostile, WriteErrorsOnStdoutFail) {
  const std::string fap = file("talk.fap", talk());
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("talk.fba"))).code, 0);
  for (const std::string& args :
       {"info " + q(fap), "info --json " + q(fap), "decode " + q(path("talk.fba")) + " -o -",
        "encode " + q(fap) + " -o -"}) {
    SCOPED_TRACE(args);
    Ran r = run(args + " >/dev/full", false);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(count(r.err, "No space left on device"), 1u) << r.err;
    EXPECT_EQ(count(r.err, "cannot write"), 1u) << r.err;
  }
}

// --help and --version whose text cannot be written fail too (they exited 0).
TEST_F(CliHostile, HelpAndVersionOnAFullStdoutFail) {
  for (const std::string args : {"--help", "--version", "render --help", "check --help"}) {
    SCOPED_TRACE(args);
    Ran r = run(args + " >/dev/full", false);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_EQ(run(args).code, 0);
  }
}

// -o naming an input is refused (exit 2) and the input stays as it was, also through a
// symbolic or hard link.
TEST_F(CliHostile, OutputThatIsAnInputIsRefused) {
  const std::string fap = file("in.fap", talk());
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("in.fba"))).code, 0);
  const std::string fba = slurp(path("in.fba"));
  fs::create_symlink("in.fap", path("link.fap"));
  fs::create_hard_link(path("in.fba"), path("hard.fba"));
  for (const std::string& args :
       {"encode " + q(fap) + " -o " + q(fap), "encode " + q(fap) + " -o " + q(path("link.fap")),
        "decode " + q(path("in.fba")) + " -o " + q(path("hard.fba")),
        "decode " + q(fap) + " -o " + q(fap)}) {
    SCOPED_TRACE(args);
    Ran r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(fap), talk());
  EXPECT_EQ(slurp(path("in.fba")), fba);
}

// A symbolic link as -o stays a link (the file it names gets the output); a FIFO stays a
// FIFO and receives the output; an empty -o is a usage error.
TEST_F(CliHostile, NonRegularOutputsAreWrittenInPlace) {
  const std::string fap = file("in.fap", talk());
  fs::create_symlink("real.fba", path("link.fba"));  // dangling until written
  Ran r = run("encode " + q(fap) + " -o " + q(path("link.fba")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(path("link.fba")));
  EXPECT_GT(fs::file_size(path("real.fba")), 0u);

  ASSERT_EQ(mkfifo(path("out.fifo").c_str(), 0600), 0);
  const std::string reader =
      "(timeout 30 cat " + q(path("out.fifo")) + " >" + q(path("got.fap")) + " &)";
  ASSERT_EQ(std::system(reader.c_str()), 0);
  r = run("decode " + q(path("real.fba")) + " -o " + q(path("out.fifo")));
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(lstat(path("out.fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  for (int i = 0; i < 100 && slurp(path("got.fap")).find("\n3 ") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(slurp(path("got.fap")).rfind("2.1 m4face 25 4\n", 0), 0u) << slurp(path("got.fap"));

  for (const char* cmd : {"encode", "decode"}) {
    r = run(std::string(cmd) + " " + q(fap) + " -o ''");
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("empty"), std::string::npos) << r.err;
  }
}

// -o /dev/stdout when stdout is a pipe: the link chain ends in "pipe:[N]", which names no
// file; the pipe is written in place (before: "cannot create a temporary file").
TEST_F(CliHostile, DevStdoutOnAPipeIsWrittenInPlace) {
  const std::string fap = file("in.fap", talk());
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("in.fba"))).code, 0);
  for (const std::string& args : {"decode " + q(path("in.fba")) + " -o /dev/stdout",
                                  "encode " + q(fap) + " -o /dev/stdout"}) {
    SCOPED_TRACE(args);
    const std::string cmd = "{ timeout 30 " + q(M4FACE_CLI_PATH) + " " + args + " 2>" +
                            q(path("err")) + "; echo $? >" + q(path("rc")) + "; } | cat >" +
                            q(path("out"));
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_EQ(slurp(path("rc")), "0\n") << slurp(path("err"));
    const std::string out = slurp(path("out"));
    if (args.rfind("decode", 0) == 0)
      EXPECT_EQ(out.rfind("2.1 m4face 25 4\n", 0), 0u) << out;
    else
      EXPECT_EQ(out, slurp(path("in.fba")));
  }
  EXPECT_EQ(entries(), (std::vector<std::string>{"err", "in.fap", "in.fba", "out", "rc"}));
}

TEST_F(CliHostile, EncodeFpsMustBeARate) {
  const std::string fap = file("in.fap", talk());
  for (const char* bad : {"nan", "inf", "-1", "0", "300", "25x"}) {
    Ran r = run("encode " + q(fap) + " --fps " + bad + " -o " + q(path("out.fba")));
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--fps: must be a "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("--fps: --fps"), std::string::npos) << r.err;  // said twice before
  }
  EXPECT_FALSE(fs::exists(path("out.fba")));
  EXPECT_EQ(run("encode " + q(fap) + " --fps 12.5 -o " + q(path("out.fba"))).code, 0);
}

// An empty stream keeps its frame rate through encode and decode.
TEST_F(CliHostile, EmptyStreamKeepsItsRate) {
  const std::string fap = file("empty.fap", "2.1 empty 25 0\n");
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("empty.fba"))).code, 0);
  Ran r = run("info " + q(path("empty.fba")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("fps:        25\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames:     0"), std::string::npos) << r.out;
  ASSERT_EQ(run("decode " + q(path("empty.fba")) + " -o " + q(path("back.fap"))).code, 0);
  EXPECT_EQ(slurp(path("back.fap")), "2.1 m4face 25 0\n");  // the bitstream carries no name
}

// A signal in the middle of encode or decode (here: waiting for more input from a FIFO
// whose writer stays open) leaves no temporary file.
TEST_F(CliHostile, SignalsLeaveNoTemporaryFiles) {
  const std::string fap = file("in.fap", talk(50));
  ASSERT_EQ(run("encode " + q(fap) + " -o " + q(path("in.fba"))).code, 0);
  const std::vector<std::string> before = entries();
  struct Case {
    std::string command, input, output;
    int sig;
  };
  const std::vector<Case> cases = {{"encode", fap, "out.fba", SIGINT},
                                   {"encode", fap, "out.fba", SIGTERM},
                                   {"decode", fap, "out.fap", SIGHUP},
                                   {"decode", fap, "out.fap", SIGQUIT},
                                   {"decode", fap, "-", SIGTERM}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.command + " " + c.output + " signal " + std::to_string(c.sig));
    ASSERT_EQ(mkfifo(path("in.fifo").c_str(), 0600), 0);
    // The writer sends the frames, then keeps the FIFO open.
    const std::string feed = "(cat " + q(c.input) + "; sleep 30) >" + q(path("in.fifo"));
    const std::string cmd = "ulimit -c 0; exec " + q(M4FACE_CLI_PATH) + " " + c.command + " " +
                            q(path("in.fifo")) + " -o " +
                            (c.output == "-" ? std::string("-") : q(path(c.output))) +
                            " >/dev/null 2>/dev/null";
    pid_t feeder = 0, pid = 0;
    const char* fargv[] = {"/bin/sh", "-c", feed.c_str(), nullptr};
    const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
    ASSERT_EQ(posix_spawn(&feeder, "/bin/sh", nullptr, nullptr, const_cast<char**>(fargv), environ),
              0);
    ASSERT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
    // Wait until the run has made its temporary file (or give it a second).
    for (int i = 0; i < 100 && entries().size() <= before.size() + 1; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ASSERT_EQ(kill(pid, c.sig), 0);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    kill(feeder, SIGKILL);
    waitpid(feeder, &status, 0);
    fs::remove(path("in.fifo"));
    EXPECT_EQ(entries(), before);
    for (const std::string& e : entries())
      if (e.find("tmp") != std::string::npos || e.find("body") != std::string::npos)
        ADD_FAILURE() << e;
    // The body of a decode to stdout goes to the system's temporary folder.
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
      if (e.path().filename().string().find("m4face-stdout.body-" + std::to_string(pid)) !=
          std::string::npos)
        ADD_FAILURE() << e.path();
  }
}

}  // namespace
