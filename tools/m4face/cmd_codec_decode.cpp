// m4face decode IN -o OUT.fap|- [--strict] [--fill-absent-pairs]: decodes an FBA bitstream (or
// reads a .fap; the format is told apart by content) and writes canonical .fap text through the
// .fap writer, which writes a temporary file and renames it at the end.
#include <iostream>
#include <memory>
#include <string>

#include "cli_output.h"
#include "command.h"
#include "m4face/codec/fap_text.h"
#include "m4face/codec/stream.h"

namespace m4face::cli {
namespace {

RunFn add_decode(CLI::App& sub) {
  struct Options {
    std::string in, out;
    bool strict = false;
    bool fill_absent_pairs = false;
  };
  auto o = std::make_shared<Options>();
  sub.add_option("input", o->in, "FBA bitstream (or .fap text), - for stdin")->required();
  sub.add_option("-o,--output", o->out, ".fap file to write, - for stdout")->required();
  sub.add_flag("--strict", o->strict, "reject what the lenient decoder tolerates");
  sub.add_flag("--fill-absent-pairs", o->fill_absent_pairs,
               "FBA: fill an untransmitted FAP from its transmitted left/right counterpart, "
               "as reference decoders do (by default it stays absent, as in the .fap it "
               "came from)");
  return [o]() -> int {
    auto target = resolve_output(o->out, {o->in});
    if (!target) {
      fail("decode", target.error().to_string());
      return kExitUsage;
    }
    if (Status s = use_stdout_for(*target); !s) return fail("decode", s.error().to_string());
    RemoveOnSignal cleanup;  // the writer's temporary files, if a signal ends the run
    codec::ReadSettings rs;
    rs.strict = o->strict;
    rs.fill_absent_pairs = o->fill_absent_pairs;
    auto stream = codec::open_fap_stream(o->in, rs);
    if (!stream) return fail("decode", stream.error().to_string());
    auto writer = codec::FapTextWriter::open(target->writer_path(), (*stream)->info());
    if (!writer) return fail("decode", writer.error().to_string());
    for (const std::string& t : (*writer)->temporary_paths()) cleanup.add(t);
    codec::FapFrame f;
    for (;;) {
      Result<bool> more = (*stream)->next(f);
      if (!more) return fail("decode", more.error().to_string());
      if (!*more) break;
      if (Status s = (*writer)->write(f); !s) return fail("decode", s.error().to_string());
    }
    if (Status s = (*writer)->commit(); !s) return fail("decode", s.error().to_string());
    for (const std::string& w : (*stream)->warnings())
      std::cerr << "m4face decode: warning: " << w << "\n";
    return kExitOk;
  };
}

}  // namespace
}  // namespace m4face::cli

M4FACE_COMMAND(decode, 50, "Decode an FBA bitstream into .fap text", m4face::cli::add_decode)
