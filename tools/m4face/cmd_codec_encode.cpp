// m4face encode IN -o OUT.fba [--quant N] [--intra-every N] [--fps F] [--time-codes]
// [--no-interpolated-pairs | --interpolate-inner-outer] [--seek-points]:
// encodes a FAP stream of either format (told apart by content) into the binary FBA
// bitstream. The output is written to a temporary file in the destination folder and
// renamed at the end, so a failed run leaves no partial file.
#include <sys/stat.h>

#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "cli_output.h"
#include "command.h"
#include "m4face/codec/fba.h"
#include "m4face/codec/stream.h"

namespace m4face::cli {
namespace {

// Writes to a temporary file next to `path` (or to stdout for "-"); commit() renames it.
// The temporary name is unique (mkstemp), so concurrent runs never share one.
class TempFileSink final : public codec::OutputSink {
 public:
  ~TempFileSink() override {
    if (file_ && file_ != stdout) {
      std::fclose(file_);
      std::remove(tmp_.c_str());
    }
  }
  Status open(const std::string& path) {
    path_ = path;
    if (path == "-") {
      file_ = stdout;
      return {};
    }
    const std::filesystem::path p(path);
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
    std::string templ = (dir / ("." + p.filename().string() + ".XXXXXX.tmp")).string();
    const int fd = mkstemps(templ.data(), 4);
    if (fd < 0)
      return make_error(
          ErrorKind::kIo,
          std::string("cannot create a temporary file in its folder: ") + std::strerror(errno),
          Location{path, -1, -1, -1, {}});
    const mode_t mask = umask(0);  // the usual mode of a new file, not mkstemp's 0600
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    tmp_ = templ;
    file_ = fdopen(fd, "wb");
    if (!file_) {
      ::close(fd);
      std::remove(tmp_.c_str());
      return make_error(ErrorKind::kIo, "cannot open " + tmp_, Location{path, -1, -1, -1, {}});
    }
    return {};
  }
  const std::string& temporary_path() const { return tmp_; }
  Status write(std::span<const uint8_t> bytes) override {
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
      return make_error(ErrorKind::kIo, std::string("write error: ") + std::strerror(errno),
                        Location{path_, -1, -1, -1, {}});
    return {};
  }
  Status commit() {
    if (file_ == stdout) {
      if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return {};
      return make_error(ErrorKind::kIo,
                        std::string("cannot write to stdout: ") + std::strerror(errno));
    }
    errno = 0;
    const bool ok = !std::ferror(file_) && std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok) {
      const std::string why = errno ? std::strerror(errno) : "write error";
      std::remove(tmp_.c_str());
      return make_error(ErrorKind::kIo, "cannot write: " + why, Location{path_, -1, -1, -1, {}});
    }
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      std::remove(tmp_.c_str());
      return make_error(ErrorKind::kIo, "cannot rename " + tmp_ + " into place: " + why,
                        Location{path_, -1, -1, -1, {}});
    }
    return {};
  }

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

int usage(const std::string& message) {
  fail("encode", message);
  return kExitUsage;
}

RunFn add_encode(CLI::App& sub) {
  struct Options {
    std::string in, out;
    int quant = 1;
    int intra_every = 250;
    double fps = 0;
    bool time_codes = false;
    bool strict = false;
    bool no_pairs = false;
    bool inner_outer = false;
    bool seek_points = false;
  };
  auto o = std::make_shared<Options>();
  sub.add_option("input", o->in, "FAP stream (.fap text or .fba), - for stdin")->required();
  sub.add_option("-o,--output", o->out, "FBA bitstream to write, - for stdout")->required();
  sub.add_option("--quant", o->quant, "fap_quant: quantiser scale 0..31 (0 = lossless)")
      ->check(CLI::Range(0, 31))
      ->capture_default_str();
  sub.add_option("--intra-every", o->intra_every, "at most this many frames between intra planes")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  sub.add_option("--fps", o->fps, "frame rate to write, 0.0001..255.9375 (default: the input's)")
      ->check(CLI::Validator(
          // CLI11 prints "--fps: " before the message.
          [](std::string& v) -> std::string {
            double x = 0;
            try {
              size_t used = 0;
              x = std::stod(v, &used);
              if (used != v.size()) return "must be a number, not " + v;
            } catch (const std::exception&) {
              return "must be a number, not " + v;
            }
            if (!(x >= 0.0001 && x <= 255.9375))
              return "must be a frame rate from 0.0001 to 255.9375, not " + v;
            return {};
          },
          "0.0001..255.9375"));
  sub.add_flag("--time-codes", o->time_codes, "write a time code in every intra plane header");
  auto* no_pairs = sub.add_flag(
      "--no-interpolated-pairs", o->no_pairs,
      "code every FAP, also those equal to their left/right counterpart (by default those "
      "are sent as 'interpolate', spec 7.1, which every decoder fills)");
  sub.add_flag("--interpolate-inner-outer", o->inner_outer,
               "also send inner/outer lip FAPs equal to their counterpart as 'interpolate': "
               "smaller, but reference decoders fill only left/right pairs and leave those "
               "FAPs stale (warns)")
      ->excludes(no_pairs);
  sub.add_flag("--seek-points", o->seek_points,
               "write a plane start code before every intra plane but the first, so players "
               "can seek and resynchronise there; costs 5 bytes per intra plane, and "
               "reference decoders lose or stop on frames next to such start codes in some "
               "streams");
  sub.add_flag("--strict", o->strict, "read the input strictly");
  return [o]() -> int {
    auto target = resolve_output(o->out, {o->in});
    if (!target) return usage(target.error().to_string());
    if (Status s = use_stdout_for(*target); !s) return fail("encode", s.error().to_string());
    RemoveOnSignal cleanup;  // the temporary output, if a signal ends the run
    codec::ReadSettings rs;
    rs.strict = o->strict;
    auto stream = codec::open_fap_stream(o->in, rs);
    if (!stream) return fail("encode", stream.error().to_string());
    codec::FbaEncoderSettings es;
    es.fap_quant = o->quant;
    es.intra_every = o->intra_every;
    es.fps = o->fps > 0 ? o->fps : (*stream)->info().fps;
    es.time_codes = o->time_codes;
    es.interpolate_pairs = !o->no_pairs;
    es.interpolate_inner_outer = o->inner_outer;
    es.seek_points = o->seek_points;
    if (o->inner_outer)
      std::cerr << "m4face encode: warning: --interpolate-inner-outer: reference MPEG-4 "
                   "decoders fill only left/right pairs; inner/outer lip FAPs sent as "
                   "'interpolate' stay stale there\n";
    TempFileSink sink;
    if (Status s = sink.open(target->writer_path()); !s)
      return fail("encode", s.error().to_string());
    cleanup.add(sink.temporary_path());
    auto enc = codec::FbaEncoder::create(es, sink);
    if (!enc) return fail("encode", enc.error().to_string());
    codec::FapFrame f;
    for (;;) {
      Result<bool> more = (*stream)->next(f);
      if (!more) return fail("encode", more.error().to_string());
      if (!*more) break;
      if (Status s = (*enc)->encode(f); !s)
        return fail("encode", o->in + ": " + s.error().to_string());
    }
    if (Status s = (*enc)->finish(); !s) return fail("encode", s.error().to_string());
    if (Status s = sink.commit(); !s) return fail("encode", s.error().to_string());
    for (const std::string& w : (*stream)->warnings())
      std::cerr << "m4face encode: warning: " << w << "\n";
    return kExitOk;
  };
}

}  // namespace
}  // namespace m4face::cli

M4FACE_COMMAND(encode, 40, "Encode a FAP stream into the binary MPEG-4 FBA bitstream",
               m4face::cli::add_encode)
