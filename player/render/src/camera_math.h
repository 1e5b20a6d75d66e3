// The camera's view and projection matrices (column-major, OpenGL conventions) and the
// projection of points to pixels, shared by the renderer and its tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "m4face/render/renderer.h"

namespace m4face::render::detail {

struct CameraMatrices {
  std::array<float, 16> view{};  // model units -> view space (camera at the origin, -z ahead)
  std::array<float, 16> proj{};  // view space -> clip space, y flipped when flip_y
  bool flip_y = false;
  float box_diagonal = 0;             // model units
  std::array<float, 3> eye{0, 0, 0};  // the camera's position, model units
};

// Frames `box` as seen from the camera's view and orbit: the distance is the smallest at
// which all eight corners fit the field of view with a 10% margin, divided by zoom. With
// a face frame (and neither camera.frame nor camera.fit_box), frames the face as Camera
// describes instead; the box then only sets the near and far planes.
CameraMatrices camera_matrices(const Camera& camera, const Box& box, int width, int height,
                               bool flip_y, const FaceFrame* face = nullptr);

struct ScreenPoint {
  float x = 0, y = 0;  // pixels from the top left of the picture
  float z = 0;         // normalised device depth, -1 (near) .. 1 (far)
  bool in_front = false;
};
// Where a point lands on the picture, after moving it `bias` model units toward the camera.
ScreenPoint project(const CameraMatrices& cam, const std::array<float, 3>& p, float bias, int width,
                    int height);

// True when a triangle of the mesh (positions #V by 3, triangles #T by 3, indices < #V)
// crosses the segment from the camera to p moved `bias` model units toward the camera.
// Scalar, O(#T).
bool occluded(const CameraMatrices& cam, const std::array<float, 3>& p, float bias,
              std::span<const float> positions, std::span<const uint32_t> triangles);

}  // namespace m4face::render::detail
