// Shared by the muscle fuzz targets: the procedural head and its default muscle set, built
// once (the readers resolve feature points and muscle names against them).
#pragma once

#include <cstdlib>
#include <string>

#include "m4face/drive/muscle_files.h"
#include "m4face/face/procedural_head.h"

namespace m4face::drive::fuzz {

struct Context {
  face::FaceModel face = face::make_procedural_head();
  MuscleSet set;
  Context() {
    auto s = default_muscle_set(face);
    if (!s.ok()) std::abort();
    set = *s;
  }
};

inline const Context& context() {
  static const Context c;
  return c;
}

// An error must name the file and have a line (text readers always locate their errors).
template <class T>
void check_error(const Result<T>& r) {
  if (r.ok()) return;
  if (r.error().where.file != "fuzz" || r.error().where.line < 1 || r.error().where.column < 1)
    std::abort();
}

}  // namespace m4face::drive::fuzz
