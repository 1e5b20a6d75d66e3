// m4face check: the options shared by its two halves, stream checks
// (cmd_player_check_stream.cpp) and face checks (cmd_player_check_face.cpp), which each
// fill a conformance::Report; cmd_player_check.cpp parses the options and prints.
#pragma once

#include <string>
#include <vector>

#include "m4face/conformance/report.h"

namespace m4face::cli {

struct CheckOptions {
  std::string stream;          // STREAM (.fap/.fba, "-" = stdin), or empty
  std::string face;            // --face F ("default" = the default head), or empty
  bool json = false;           // --json
  std::string report_dir;      // --report DIR
  std::vector<int> faps;       // --fap N,M (empty: all)
  bool quick = false;          // --quick
  bool no_fold_guard = false;  // --no-fold-guard: the unguarded fold counts are the verdict
  bool no_complete = false;    // --no-complete: the face as its files are
  std::string verify_md5;      // --verify MD5 (32 hex digits)
  bool hash = false;           // --hash
  bool framecrc = false;       // --framecrc
  double displacement_tolerance = 0.02;  // --tolerance-displacement
  double rotation_tolerance = 0.01;      // --tolerance-rotation
  double leak_tolerance = 0.01;          // --tolerance-leak
  std::string cache_dir;  // --cache-dir DIR: where the deformer's coefficients are kept
  bool quiet = false;
};

// Stream conformance of opts.stream into `report` (and what --hash/--framecrc print to
// stdout). Returns kExitOk when the checks could run (pass or fail is in the report),
// another exit code (after printing the error) when they could not.
int check_stream(const CheckOptions& opts, conformance::Report& report);

// Face conformance of opts.face, with opts.stream played on it when given; writes the
// HTML report when opts.report_dir is set. Same return convention.
int check_face(const CheckOptions& opts, conformance::Report& report);

// --report DIR without a face (cmd_player_check_report.cpp): opts.report_dir/index.html
// for `report` (conformance/html_report.h), no pictures. A face check writes its report
// with write_face_report (cmd_player_check_face_report.h), which poses the pictures. The
// folder is built under a hidden temporary name next to DIR and renamed into place: a
// failure leaves DIR as it was. DIR is replaced only when it is absent, empty, or a former
// report (holds index.html). Returns kExitOk, or kExitFailure after printing the error.
int write_report(const CheckOptions& opts, const conformance::Report& report);

}  // namespace m4face::cli
