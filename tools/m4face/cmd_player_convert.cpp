// m4face convert IN -o OUT [--to fap|fba|csv] [--mapping M.json] [--fps R] [--quant N]
// ARKit blendshape captures (Live Link Face CSV, or JSON) to FAP streams (.fap text or the
// FBA bitstream) and FAP streams back to ARKit CSV, through the documented mapping
// (player/interop/src/arkit_mapping.cpp) or a JSON file overriding it.
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli_output.h"
#include "cmd_player_common.h"
#include "command.h"
#include "m4face/codec/fap_text.h"
#include "m4face/codec/fba.h"
#include "m4face/drive/resolver.h"
#include "m4face/drive/timing.h"
#include "m4face/interop/arkit.h"
#include "m4face/interop/capture_stream.h"

namespace m4face::cli {
namespace {

// The largest --mapping file read (a full mapping is a few KiB): the library's limit.
constexpr uint64_t kMaxMappingBytes = interop::ArkitMapping::kMaxMappingBytes;

constexpr const char* kCmd = "convert";

struct Options {
  std::string in, out, to, mapping;
  double fps = 0;  // 0: not given
  bool fps_given = false;
  int quant = 1;
  bool strict = false;
};

std::string extension_of(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e.empty() ? e : e.substr(1);
}

// Bytes to a temporary file next to `path` (or stdout for "-"), renamed by commit().
class TempSink final : public codec::OutputSink {
 public:
  ~TempSink() override {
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
    tmp_ = (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(getpid())))
               .string();
    file_ = std::fopen(tmp_.c_str(), "wb");
    if (!file_)
      return make_error(ErrorKind::kIo, "cannot create " + tmp_, Location{path, -1, -1, -1, {}});
    return {};
  }
  const std::string& temporary_path() const { return tmp_; }
  Status write(std::span<const uint8_t> bytes) override {
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
      return make_error(ErrorKind::kIo, "write error", Location{path_, -1, -1, -1, {}});
    return {};
  }
  Status commit() {
    if (file_ == stdout)
      return std::fflush(stdout) == 0 ? Status{}
                                      : Status(make_error(ErrorKind::kIo, "write error on stdout"));
    const bool ok = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      std::remove(tmp_.c_str());
      return make_error(ErrorKind::kIo, "cannot write", Location{path_, -1, -1, -1, {}});
    }
    return {};
  }

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

int usage(const std::string& m) {
  fail(kCmd, m);
  return kExitUsage;
}

void warn(const std::string& w) {
  std::cerr << "m4face convert: warning: " << w << "\n";
}

int run(const Options& o) {
  std::string to = o.to.empty() ? extension_of(o.out) : o.to;
  if (to != "fap" && to != "fba" && to != "csv")
    return usage("cannot tell the output format from \"" + o.out +
                 "\": name it .fap, .fba or .csv, or give --to");
  if (!(o.fps >= 0) || !std::isfinite(o.fps) || (o.fps_given && o.fps == 0))
    return usage("--fps must be a frame rate above 0");
  // The output as every command checks it: never an input, a link stays a link, a FIFO
  // or a device is written in place (never replaced by a regular file).
  auto target = resolve_output(o.out, {o.in, o.mapping});
  if (!target) return usage(target.error().to_string());
  if (Status s = use_stdout_for(*target); !s) return fail(kCmd, s.error().to_string());
  const std::string out = target->writer_path();
  RemoveOnSignal cleanup;  // the temporary output, if a signal ends the run
  // Opens `sink` on the output and registers its temporary file for removal on a signal.
  auto open_sink = [&](TempSink& sink) {
    Status s = sink.open(out);
    if (s) cleanup.add(sink.temporary_path());
    return s;
  };
  interop::ArkitMapping mapping = interop::ArkitMapping::standard();
  if (!o.mapping.empty()) {
    // The option's own check (a regular file, named as the option) before the library's
    // (which has the same limit and would also read a FIFO once).
    if (Status s = check_side_file(o.mapping, kMaxMappingBytes, "--mapping file"); !s.ok())
      return fail(kCmd, s.error().to_string());
    auto m = interop::ArkitMapping::load_overrides(o.mapping, mapping, kMaxMappingBytes);
    if (!m.ok()) return fail(kCmd, m.error().to_string());
    mapping = *m;
  }
  auto input = StreamInput::open(o.in);
  if (!input.ok()) return fail(kCmd, input.error().to_string());
  const bool capture = o.in == "-" ? [&] {
    // stdin was copied to a file without an extension: sniff its content.
    char buf[4096];
    std::FILE* f = std::fopen(input->path().c_str(), "rb");
    size_t got = f ? std::fread(buf, 1, sizeof buf, f) : 0;
    if (f) std::fclose(f);
    return interop::sniff_capture(std::string_view(buf, got)) != interop::CaptureFormat::kNone;
  }()
                                   : interop::is_capture_file(o.in);

  std::unique_ptr<codec::FapStream> stream;
  if (capture) {
    interop::CaptureReadSettings cs;
    cs.fps = o.fps;
    cs.warn = warn;
    // The capture is read whole: its size is checked first (a FIFO or stdin was copied
    // by StreamInput, within its own limit; a regular file is checked here).
    if (Status s = check_side_file(input->path(), static_cast<uint64_t>(cs.max_bytes), "capture");
        !s.ok())
      return fail(kCmd, input->rename(s.error()).to_string());
    auto cap = interop::read_capture(input->path(), cs);
    if (!cap.ok()) return fail(kCmd, input->rename(cap.error()).to_string());
    if (to == "csv") {  // capture -> capture: rewritten in the canonical column order
      TempSink sink;
      if (Status s = open_sink(sink); !s) return fail(kCmd, s.error().to_string());
      const std::string text = interop::write_arkit_csv(*cap);
      if (Status s = sink.write({reinterpret_cast<const uint8_t*>(text.data()), text.size()}); !s)
        return fail(kCmd, s.error().to_string());
      if (Status s = sink.commit(); !s) return fail(kCmd, s.error().to_string());
      return kExitOk;
    }
    stream = interop::capture_stream(std::move(*cap), mapping, o.in == "-" ? "capture" : o.in);
  } else {
    codec::ReadSettings rs;
    rs.strict = o.strict;
    auto s = codec::open_fap_stream(input->path(), rs);
    if (!s.ok()) return fail(kCmd, input->rename(s.error()).to_string());
    stream = std::move(*s);
  }

  codec::FapFrame frame;
  int64_t frames = 0;
  if (to == "fap") {
    codec::StreamInfo info = stream->info();
    info.format = "fap";
    if (capture && info.name.size() > 0)
      info.name = std::filesystem::path(info.name).stem().string();
    auto w = codec::FapTextWriter::open(out, info);
    if (!w.ok()) return fail(kCmd, w.error().to_string());
    for (const std::string& t : (*w)->temporary_paths()) cleanup.add(t);
    for (;;) {
      auto more = stream->next(frame);
      if (!more.ok()) return fail(kCmd, input->rename(more.error()).to_string());
      if (!*more) break;
      if (Status s = (*w)->write(frame); !s) return fail(kCmd, s.error().to_string());
      ++frames;
    }
    if (Status s = (*w)->commit(); !s) return fail(kCmd, s.error().to_string());
  } else if (to == "fba") {
    codec::FbaEncoderSettings es;
    es.fap_quant = o.quant;
    es.fps = stream->info().fps;
    TempSink sink;
    if (Status s = open_sink(sink); !s) return fail(kCmd, s.error().to_string());
    auto enc = codec::FbaEncoder::create(es, sink);
    if (!enc.ok()) return fail(kCmd, enc.error().to_string());
    for (;;) {
      auto more = stream->next(frame);
      if (!more.ok()) return fail(kCmd, input->rename(more.error()).to_string());
      if (!*more) break;
      if (Status s = (*enc)->encode(frame); !s)
        return fail(kCmd, o.in + ": " + s.error().to_string());
      ++frames;
    }
    if (Status s = (*enc)->finish(); !s) return fail(kCmd, s.error().to_string());
    if (Status s = sink.commit(); !s) return fail(kCmd, s.error().to_string());
  } else {
    // FAP stream -> ARKit weights: resolve held and high-level FAPs first (the player's
    // default rules), then the least squares of the mapping per frame.
    interop::ArkitCapture cap;
    drive::FrameClock clock(stream->info().fps);
    cap.fps = clock.fps();
    drive::FapResolver resolver;
    drive::FapValues values;
    codec::FapFrame full;
    for (;;) {
      auto more = stream->next(frame);
      if (!more.ok()) return fail(kCmd, input->rename(more.error()).to_string());
      if (!*more) break;
      resolver.resolve(frame, values);
      full = codec::FapFrame{};
      for (int f = 3; f <= fapu::kNumFaps; ++f)
        full.set(f, static_cast<int32_t>(std::llround(std::clamp(values.get(f), -2e9, 2e9))));
      full.time_s = clock.time_of(frame);
      interop::ArkitFrame af;
      mapping.to_arkit(full, af);
      cap.frames.push_back(af);
      ++frames;
    }
    cap.has_eye_rotations = cap.has_head_rotations = true;
    TempSink sink;
    if (Status s = open_sink(sink); !s) return fail(kCmd, s.error().to_string());
    const std::string text = interop::write_arkit_csv(cap);
    if (Status s = sink.write({reinterpret_cast<const uint8_t*>(text.data()), text.size()}); !s)
      return fail(kCmd, s.error().to_string());
    if (Status s = sink.commit(); !s) return fail(kCmd, s.error().to_string());
  }
  for (const std::string& w : stream->warnings()) warn(w);
  if (o.out != "-")
    std::cerr << "m4face convert: wrote " << frames << " frames (" << to << ", "
              << stream->info().fps << " fps) to " << o.out << "\n";
  return kExitOk;
}

RunFn add_convert(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option(
         "input", o->in,
         "ARKit capture (Live Link Face .csv or .json) or FAP stream (.fap, .fba); - for stdin")
      ->required();
  sub.add_option("-o,--output", o->out, "Output: .fap, .fba or .csv (- for stdout, with --to)")
      ->required();
  sub.add_option("--to", o->to,
                 "Output format: fap, fba or csv (default: from the output's extension)");
  sub.add_option("--mapping", o->mapping,
                 "JSON file overriding rows of the ARKit -> FAP mapping (see README)");
  sub.add_option("--fps", o->fps,
                 "The capture's frame rate, above 0 (default: inferred from its timecodes)")
      ->each([o](const std::string&) { o->fps_given = true; });
  sub.add_option("--quant", o->quant, "fap_quant of the .fba output (0..31)")
      ->check(CLI::Range(0, 31))
      ->capture_default_str();
  sub.add_flag("--strict", o->strict, "Read a FAP stream input strictly");
  return [o]() -> int { return run(*o); };
}

}  // namespace

M4FACE_COMMAND(convert, 45, "Convert ARKit blendshape captures (CSV, JSON) to FAP streams and back",
               add_convert)

}  // namespace m4face::cli
