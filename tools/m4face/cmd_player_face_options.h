// The face options every command that loads a face shares: --face F (the default head
// without it) and --no-complete (procedural eyeballs, teeth, tongue and mouth cavity for
// a face that lacks them, m4face/face/complete.h; on by default).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "m4face/face/complete.h"
#include "m4face/face/face_loader.h"

namespace m4face::cli {

inline constexpr const char* kNoCompleteHelp =
    "Show the face as its files are: do not add procedural eyeballs, teeth, tongue or a mouth "
    "cavity where it lacks them";

inline void add_complete_flag(CLI::App& sub, bool& no_complete) {
  sub.add_flag("--no-complete", no_complete, kNoCompleteHelp);
}

// Loads `path` (the default head when empty) and, when `complete`, adds what it lacks
// (complete_face, with lo.warn); the names of the parts added go to `completed`.
inline Result<face::FaceModel> load_command_face(const std::string& path,
                                                 const face::LoadOptions& lo, bool complete,
                                                 std::vector<std::string>* completed = nullptr) {
  auto f = path.empty() ? face::load_default_face(lo) : face::load_face(path, lo);
  if (!f.ok() || !complete) return f;
  face::CompleteOptions co;
  co.warn = lo.warn;
  auto added = face::complete_face(f.value(), co);
  if (!added.ok()) return added.error();
  if (completed) *completed = std::move(added).value();
  return f;
}

}  // namespace m4face::cli
