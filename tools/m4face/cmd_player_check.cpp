// m4face check STREAM | --face F [STREAM]: conformance of FAP streams, FBA bitstreams and
// faces (conformance/README.md defines every check). Exit 0 when every check passes, 1
// when one fails or the input cannot be read, 2 on a usage error.
#include <cmath>
#include <iostream>
#include <span>
#include <sstream>

#include "cmd_player_check.h"
#include "cmd_player_common.h"
#include "cmd_player_face_options.h"
#include "command.h"

namespace m4face::cli {
namespace {

// A relative tolerance: a number from 0 to 1 (CLI::Range lets NaN through, which then
// passed every check it governs).
CLI::Validator fraction(const std::string& name) {
  return CLI::Validator(
      [name](std::string& v) -> std::string {
        try {
          size_t used = 0;
          const double x = std::stod(v, &used);
          if (used == v.size() && x >= 0 && x <= 1) return {};
        } catch (const std::exception&) {
        }
        return name + " must be a number from 0 to 1, not " + v;
      },
      "0..1");
}

RunFn add_check(CLI::App& sub) {
  auto o = std::make_shared<CheckOptions>();
  auto fap_list = std::make_shared<std::string>();
  sub.add_option("stream", o->stream, "FAP stream (.fap or .fba), - for stdin");
  sub.add_option("--face", o->face, "check this face (a face JSON, a mesh, or 'default')");
  sub.add_flag("--json", o->json, "print one JSON object instead of the summary");
  sub.add_option("--report", o->report_dir, "write an HTML report (index.html) into DIR");
  sub.add_option("--fap", *fap_list, "only these FAPs, e.g. 3,19,48 (face checks)");
  sub.add_flag("--quick", o->quick, "fewer values per FAP (face checks)");
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "judge the face without the fold guard (the report shows both)");
  add_complete_flag(sub, o->no_complete);
  sub.add_option("--verify", o->verify_md5, "fail unless the decoded frames' MD5 is this");
  sub.add_flag("--hash", o->hash, "print the MD5 of the decoded frames");
  sub.add_flag("--framecrc", o->framecrc, "print one CRC-32 per decoded frame");
  sub.add_option("--tolerance-displacement", o->displacement_tolerance,
                 "relative feature-point displacement tolerance (default 0.02)")
      ->check(fraction("--tolerance-displacement"));
  sub.add_option("--tolerance-rotation", o->rotation_tolerance,
                 "relative rotation-angle tolerance (default 0.01)")
      ->check(fraction("--tolerance-rotation"));
  sub.add_option(
         "--tolerance-leak", o->leak_tolerance,
         "locality: allowed motion outside the FAP's regions, relative (default 0.01); also the "
         "share of the feature point's motion a vertex needs to be judged by continuity")
      ->check(fraction("--tolerance-leak"));
  sub.add_option("--cache-dir", o->cache_dir, kCacheDirHelp)
      ->check(CLI::Validator([](std::string& v) { return cache_dir_problem(v); }, "FOLDER"));
  sub.add_flag("--quiet", o->quiet, "no progress output");
  return [o, fap_list, &sub]() -> int {
    if (o->stream.empty() && o->face.empty()) {
      std::cerr << "m4face check: give a STREAM, --face F, or both (see --help)\n";
      return kExitUsage;
    }
    // An option of the other kind of check would be ignored: say so instead.
    const bool face = !o->face.empty();
    const char* const stream_only[] = {"--verify", "--hash", "--framecrc"};
    const char* const face_only[] = {"--fap",
                                     "--quick",
                                     "--no-fold-guard",
                                     "--no-complete",
                                     "--tolerance-displacement",
                                     "--tolerance-rotation",
                                     "--tolerance-leak",
                                     "--cache-dir"};
    for (const char* name : face ? std::span<const char* const>(stream_only)
                                 : std::span<const char* const>(face_only)) {
      if (sub.count(name) == 0) continue;
      std::cerr << "m4face check: " << name
                << (face ? " applies to stream checks (m4face check STREAM), not to --face"
                         : " applies to face checks (--face F)")
                << "\n";
      return kExitUsage;
    }
    if (!fap_list->empty()) {
      std::stringstream s(*fap_list);
      std::string tok;
      while (std::getline(s, tok, ',')) {
        try {
          size_t used = 0;
          const int f = std::stoi(tok, &used);
          if (used != tok.size() || f < 1 || f > 68) throw std::out_of_range(tok);
          o->faps.push_back(f);
        } catch (const std::exception&) {
          std::cerr << "m4face check: --fap: '" << tok << "' is not a FAP number 1..68\n";
          return kExitUsage;
        }
      }
    }
    conformance::Report report;
    const int rc = o->face.empty() ? check_stream(*o, report) : check_face(*o, report);
    if (rc != kExitOk) return rc;
    // A face check writes its report itself (it has the driver that poses the pictures).
    if (!o->report_dir.empty() && o->face.empty()) {
      if (const int wr = write_report(*o, report); wr != kExitOk) return wr;
    }
    if (o->json)
      std::cout << conformance::to_json(report) << "\n";
    else
      // The first 50 failures (a stream with a blank at the end of every line has hundreds);
      // --json lists them all.
      conformance::print_summary(report, std::cout, 50);
    std::cout.flush();
    if (!std::cout) return fail("check", "cannot write to standard output");
    return report.ok() ? kExitOk : kExitFailure;
  };
}

}  // namespace

M4FACE_COMMAND(check, 25, "Check the conformance of a FAP stream, an FBA bitstream or a face",
               add_check)

}  // namespace m4face::cli
