// The seam between the face half of `m4face check` (cmd_player_check_face.cpp, which runs
// the checks) and its HTML report (--report DIR; the report half of issue 13 defines
// write_face_report, rendering FaceCheck::poses with the render module and plotting
// FaceCheck::faps as SVG).
#pragma once

#include "cmd_player_check.h"
#include "m4face/conformance/face.h"
#include "m4face/face/face_model.h"

namespace m4face::cli {

// Writes opts.report_dir/index.html (and its pictures) for `check` of `face`.
// `check.report` holds every check (face and, with a STREAM, stream checks) as the
// terminal summary prints them. Pictures: drive each pose's values with a Driver built
// from `face` and `driver` (driver.deform.fold_guard already says what the verdict
// judged). Returns kExitOk, or prints the error and returns kExitFailure (nothing half
// written: a temporary folder renamed).
int write_face_report(const CheckOptions& opts, const conformance::FaceCheck& check,
                      const face::FaceModel& face, const drive::DriverSettings& driver);

}  // namespace m4face::cli
