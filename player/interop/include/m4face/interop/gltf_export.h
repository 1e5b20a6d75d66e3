// Exporting a face animated by a FAP stream as one binary glTF 2.0 file (.glb), for
// Blender, three.js, Unity, Unreal and any other glTF reader.
//
// What the file holds:
// - The face's parts as primitives with POSITION, NORMAL, TEXCOORD_0 (glTF's v runs
//   down: v = 1 - the face's v), COLOR_0 when the face has vertex colours other than
//   white, and a metallic-roughness material per part (the part's colour as the base
//   colour factor, its texture embedded as PNG). Model units, with the root node scaled
//   to metres (unit_mm / 1000); MPEG-4's frame is glTF's (y up, the face looks along +z).
// - The head as a node turning about feature point 7.1 (the driver's head pitch, yaw and
//   roll as a rotation channel), and every part that moves rigidly relative to the head
//   over the whole animation (eyeballs, upper teeth, lower teeth with the jaw: found by
//   fitting a rotation and translation per frame, Kabsch, and kept when no vertex is off
//   by more than a quarter of the error bound) as its own node with rotation and
//   translation channels.
// - The rest (the skin and whatever else deforms) as one mesh with morph targets and a
//   weights channel. Default: a truncated principal component basis of the frames'
//   displacements in the head's frame (uncentred, so the first component carries the
//   mean), as few targets as keep every vertex of every frame within `max_error_mm` of the
//   driver's position, each scaled to its largest use so that the weights stay in -1..1.
//   per_fap_targets: a rig any FAP-aware engine can drive (src/gltf_rig.h): one target per
//   low-level FAP the face responds to, the displacement per FAP unit (measured at a moderate
//   value, so the jaw's arc and the fold guard are linearised), named by FAP in
//   mesh.extras.targetNames and weighted by the resolved FAP value (max(value, 0) for a
//   unidirectional FAP), plus corrective targets (the lip-corner and the jaw and lower-lip
//   rules) weighted by functions of the FAP values; mesh.extras.targetWeights describes
//   every target's function (docs/formats.md §9). Its error is reported, not bounded. Only the
//   eyeballs are nodes there: the teeth are targets too.
// - Keyframes at the frames' times (the stream's own, or k / fps when resampled), with
//   one more key at the stream's end time (the last frame's time + 1 / fps) holding the
//   last pose, so the animation lasts as long as the stream. LINEAR interpolation.
//
// Memory: the whole animation is held while the basis is computed (frames x vertices x
// 6 floats); GltfSettings::max_floats bounds it. Not a frame-loop path: this is an export.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/resolver.h"
#include "m4face/fapu/result.h"

namespace m4face::interop {

struct GltfSettings {
  bool per_fap_targets = false;
  double max_error_mm = 0.5;       // the bound of the principal component basis (> 0)
  int max_targets = 128;           // more needed than this is an error naming the error reached
  double fps = 0;                  // > 0: resample the stream at this rate (FapSampler)
  drive::ResolveSettings resolve;  // for the sampler when fps > 0
  int64_t max_floats = int64_t{1} << 28;
  // The probe value of per-FAP targets: FAP units for distance FAPs, AU for angles.
  double probe_units = 256, probe_au = 20000;
};

struct GltfReport {
  int64_t frames = 0;
  int64_t dropped_frames = 0;  // frames at or before the previous frame's time
  double duration_s = 0;
  int targets = 0;
  double max_error_mm = 0;  // over every vertex of every frame, against the driver
  double rms_error_mm = 0;
  int64_t morph_vertices = 0;
  std::vector<std::string> rigid_parts, static_parts, morph_parts;
  int64_t bytes = 0;
};

// Drives `driver` with `stream` (every stream frame through Driver::apply(FapFrame), or
// resampled at settings.fps) and writes `path` (temporary file, then renamed).
// Errors: the stream's, kLimitExceeded when the animation is too large for max_floats or
// the bound needs more than max_targets, kInvalid for an empty stream, kIo.
Status export_gltf(drive::Driver& driver, codec::FapStream& stream, const GltfSettings& settings,
                   const std::string& path, GltfReport* report = nullptr);

}  // namespace m4face::interop
