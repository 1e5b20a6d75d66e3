// Writing a deformed face as Wavefront OBJ, so an animation can be taken into other tools.
#pragma once

#include <span>
#include <string>

#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

// Writes `face` with `positions` (#V by 3 model units, or empty for the neutral face) and
// `normals` (#V by 3, or empty for none) to `path`: one OBJ object ("o <part name>") per
// part, in part order; the vertices in FaceModel order, so OBJ vertex k (1-based) is
// FaceModel vertex k - 1 and the numbering matches `m4face face --json`; UVs when the
// face has them; each part's triangles as faces. Coordinates in model units with 9
// significant digits. Written to a temporary file in the same folder (a unique name per
// call) and renamed, so a failure leaves no partial file; "-" writes to stdout. kUsage for
// arrays of the wrong size, kIo on write errors (with the system's reason).
Status write_obj(const face::FaceModel& face, std::span<const float> positions,
                 std::span<const float> normals, const std::string& path);

}  // namespace m4face::drive
