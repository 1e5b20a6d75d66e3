// Face conformance (`m4face check --face F [STREAM]`, issue 13): what a face does when the
// standard's FAPs drive it, checked against the standard's definitions. Every check's id,
// what it drives, what it measures, its tolerance and its reason are in the table of
// conformance/README.md ("Face checks"); the ids are the k*Id constants below.
//
// The verdict judges what users get, the fold guard on. The folds the DFFD alone leaves
// (the guard off) are measured too, at every FAP's range limits, and shown in the report;
// FaceCheckSettings::fold_guard_verdict = false (--no-fold-guard) makes them the verdict.
//
// For the HTML report (the command renders the pictures; this library never renders):
// FaceCheck::faps holds, per FAP, the values tried with expected and measured
// displacement (one SVG plot per FAP), and FaceCheck::poses the FAP values to picture
// (each applicable FAP at its two range limits, failures first; then each viseme and
// expression in order).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/conformance/report.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/fap_values.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::conformance {

// Check ids (Check::id) of the face checks, in the order the report lists their groups.
inline constexpr const char* kFaceLoadId = "face.load";                    // the loader's verdict
inline constexpr const char* kFpPresentId = "fp.present";                  // one per feature point
inline constexpr const char* kFpSideId = "fp.side";                        // left points on +x
inline constexpr const char* kFpMirrorId = "fp.mirror";                    // L/R pairs mirror
inline constexpr const char* kFpMidlineId = "fp.midline";                  // midline points on it
inline constexpr const char* kFapuRatioId = "fapu.ratio";                  // IRISD0/ES0, ...
inline constexpr const char* kFapuScaleId = "fapu.scale";                  // ES0 in mm
inline constexpr const char* kFapApplicableId = "fap.applicable";          // n/a FAPs, with why
inline constexpr const char* kFapMotionId = "fap.motion";                  // value x FAPU
inline constexpr const char* kFapUnidirectionalId = "fap.unidirectional";  // negatives: still
inline constexpr const char* kFapLocalityId = "fap.locality";              // nothing else moves
inline constexpr const char* kFapSymmetryId = "fap.symmetry";              // mirrored FAP pairs
inline constexpr const char* kFapFoldsId = "fap.folds";                    // no folded skin, limits
inline constexpr const char* kFapFiniteId = "fap.finite";                  // no NaN, limits
inline constexpr const char* kFapContinuityId = "fap.continuity";          // ramp without jumps
inline constexpr const char* kVisemeId = "hl.viseme";                      // 15 visemes
inline constexpr const char* kExpressionId = "hl.expression";              // 6 expressions
inline constexpr const char* kStreamFramesId = "stream.frames";            // STREAM on the face
inline constexpr const char* kMuscleFoldsId = "muscle.folds";              // muscle expressions
inline constexpr const char* kMuscleMotionId = "muscle.motion";            // their feature points

struct FaceCheckSettings {
  std::vector<int> faps;                 // low-level FAPs to check (3..68); empty: all
  bool quick = false;                    // 4 values per FAP instead of 8 (same ramp)
  bool fold_guard_verdict = true;        // false: the folds without the guard decide fap.folds
  double displacement_tolerance = 0.02;  // fap.motion, translations, relative
  double rotation_tolerance = 0.01;      // fap.motion, rotations, relative to the angle
  double leak_tolerance = 0.01;          // fap.locality, relative to the FP's displacement
  double mirror_tolerance = 0.1;         // fp.mirror / fp.midline, fraction of ES0
  int ramp_steps = 50;                   // fap.continuity
  double jump_factor = 3;                // fap.continuity: max step <= factor x mean step
  // muscle.folds / muscle.motion: the built-in muscle expressions (drive::MuscleDriver with
  // the face's default muscle set) at weight 1 and at this over-full weight.
  bool muscles = true;
  double muscle_overfull = 2;
  // The driver under test: routing (tests break it on purpose), high-level table, cache.
  // deform.fold_guard is set by the check itself (both ways). deform.cache_dir empty: the
  // coefficients are kept in a temporary folder for the check's own drivers and removed
  // with it, never written beside the face file.
  drive::DriverSettings driver;
  int threads = 0;  // worker threads for the FAP checks; 0: the machine's cores
  std::function<void(const std::string&)> progress;  // "FAP 19 ...": may be empty
};

// One value tried of one FAP (report: one point of its plot).
struct FapSample {
  double value = 0;  // FAP units
  // The feature point's displacement along the FAP's axis (translations, mm) or the
  // rotation angle (rotations, rad): what the standard says and what the face did.
  double expected = 0;
  double measured = 0;
  bool pass = true;          // every check of this value passed (motion, locality, ...)
  int folds = -1;            // folded skin triangles, guard on (-1: not counted at this value)
  int folds_unguarded = -1;  // the same with the guard off (counted at the limits)
};

struct FapCurve {
  int fap = 0;             // 3..68
  std::string name;        // "open_jaw"
  std::string unit;        // of expected/measured: "mm" or "rad"
  bool applicable = true;  // false: the face cannot show it (why in `reason`)
  std::string reason;
  bool pass = true;                // every check of this FAP passed
  std::vector<FapSample> samples;  // in increasing value, both limits included
};

// A pose to picture in the report: drive `values` (through Driver::apply(FapValues)).
struct Pose {
  std::string label;  // "FAP 3 open_jaw = 1080", "viseme 1 PP", "expression 6 surprise"
  std::string kind;   // "fap", "viseme" or "expression"
  int fap = 0;        // the FAP for kind "fap", else 0
  int number = 0;     // the viseme (0..14) or expression (1..6) number, else 0
  double value = 0;   // the FAP's value for kind "fap"
  drive::FapValues values;
  bool pass = true;  // its checks passed
};

// Where check_face()'s time went: CPU seconds of the threads that did each part (summed
// over the workers; the machine's load does not inflate them as it does wall time), and
// the wall time of the whole. `m4face check` prints them with M4FACE_TIMINGS=1.
struct FaceCheckTimings {
  double wall = 0;             // check_face, start to end
  double drivers_first = 0;    // the first driver: control points, coefficients or the cache
  double drivers_workers = 0;  // the workers' drivers (from the cache) and probes
  double ramp_apply = 0;       // fap.continuity: the verdict driver's apply on the ramps
  double ramp_steps = 0;       // fap.continuity: each vertex's path and largest step
  double probe_apply = 0;      // the verdict driver's apply at values off the ramps
  double probe_measure = 0;    // measuring each value (motion, locality, finite, folds)
  double other_apply = 0;      // the other driver (guard the other way) at the limits
  double high_level = 0;       // visemes and expressions
  double muscles = 0;          // muscle expressions (their drivers included)
  int64_t ramp_applies = 0, probe_applies = 0, other_applies = 0;
  std::vector<std::pair<int, double>> per_fap;  // (FAP, CPU seconds of its job), FAP order

  // The CPU seconds of every part above (not wall).
  double cpu() const {
    return drivers_first + drivers_workers + ramp_apply + ramp_steps + probe_apply + probe_measure +
           other_apply + high_level + muscles;
  }
  // Adds another share's times and counts (the workers' into the total); per_fap and wall
  // are the whole check's, not a share's, and stay as they are.
  FaceCheckTimings& operator+=(const FaceCheckTimings& o) {
    drivers_first += o.drivers_first;
    drivers_workers += o.drivers_workers;
    ramp_apply += o.ramp_apply;
    ramp_steps += o.ramp_steps;
    probe_apply += o.probe_apply;
    probe_measure += o.probe_measure;
    other_apply += o.other_apply;
    high_level += o.high_level;
    muscles += o.muscles;
    ramp_applies += o.ramp_applies;
    probe_applies += o.probe_applies;
    other_applies += o.other_applies;
    return *this;
  }
};

struct FaceCheck {
  Report report;               // kind "face"
  FaceCheckTimings timings;    // check_face's
  std::vector<FapCurve> faps;  // FAPs checked, in FAP order
  std::vector<Pose> poses;     // fap poses (failing first), visemes 0-14, expressions 1-6
  // With a stream: frames played and the (0-based) frames that folded or had NaN.
  int64_t frames_checked = 0;
  std::vector<int64_t> failing_frames;
};

// A face loaded for checking. When the loader refuses it for its feature points or
// FAPUs, the face is loaded again without requiring them (so every problem is listed at
// once) and `drivable` is false: the feature point and FAPU checks still run.
struct LoadedFace {
  face::FaceModel face;
  bool drivable = true;
  Report report;  // face.load (and its error when refused)
};
// `path`: a face JSON or mesh; "default" is the default head. Error only when the file
// cannot be loaded at all (missing, unreadable, not a face).
// `complete`: add procedural parts the face lacks (face/complete.h), as the players do.
Result<LoadedFace> load_face_for_check(const std::string& path,
                                       const std::function<void(const std::string&)>& warn = {},
                                       bool complete = false);

// The feature point and FAPU checks alone (no driver; safe on a face that is not drivable).
void check_feature_points(const face::FaceModel& face, const FaceCheckSettings& settings,
                          Report& report);

// Every face check. Error only when the driver cannot be built (its error).
Result<FaceCheck> check_face(const face::FaceModel& face, const FaceCheckSettings& settings = {});

// The stream played on the face (stream order, Driver::apply(FapFrame)), every frame
// checked for folded skin triangles and NaN; appends stream.frames checks to `out`.
Status check_face_stream(const face::FaceModel& face, codec::FapStream& stream,
                         const FaceCheckSettings& settings, FaceCheck& out);

// The FAP's largest |value| checked (the standard's range; drive::conformance_range).
double face_check_range(int fap);

}  // namespace m4face::conformance
