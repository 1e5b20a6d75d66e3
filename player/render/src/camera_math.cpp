#include "camera_math.h"

#include <algorithm>
#include <cmath>

#include "m4face/face/vec3.h"

namespace m4face::render::detail {
namespace {

using namespace face::vec3_ops;

constexpr float kPi = 3.14159265358979f;

// A unit vector, (0, 0, 1) for a zero one. Divided by the length, not scaled by its
// reciprocal as face::normalize is: the camera (and so every golden picture) stays the same
// to the bit.
Vec3f normalized(const Vec3f& a) {
  const float len = norm(a);
  return len > 0 ? a / len : Vec3f{0, 0, 1};
}

float base_yaw_deg(View v) {
  switch (v) {
    case View::kFront:
      return 0.0f;
    case View::kSide:
      return 90.0f;
    case View::kThreeQuarter:
      return 35.0f;
    case View::kBust:
      return 0.0f;
  }
  return 0.0f;
}

}  // namespace

CameraMatrices camera_matrices(const Camera& camera, const Box& box, int width, int height,
                               bool flip_y, const FaceFrame* face) {
  const Vec3f box_center = {(box.min[0] + box.max[0]) / 2, (box.min[1] + box.max[1]) / 2,
                            (box.min[2] + box.max[2]) / 2};
  Vec3f center = box_center;
  const Vec3f half = box.max - box_center;
  const float radius = std::max(norm(half), 1e-6f);

  const float yaw = (base_yaw_deg(camera.view) + camera.yaw_deg) * kPi / 180.0f;
  const float pitch = std::clamp(camera.pitch_deg, -89.0f, 89.0f) * kPi / 180.0f;
  // Unit vector from the centre toward the camera; yaw 0 is the front (+z), yaw 90 is +x.
  const Vec3f back = {std::sin(yaw) * std::cos(pitch), std::sin(pitch),
                      std::cos(yaw) * std::cos(pitch)};
  const Vec3f right = normalized(cross(-back, Vec3f{0, 1, 0}));
  const Vec3f up = cross(right, -back);

  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const float fov = std::clamp(camera.fov_y_deg, 1.0f, 150.0f) * kPi / 180.0f;
  const float tan_v = std::tan(fov / 2) / 1.1f;
  const float tan_h = tan_v * aspect;
  float distance = 0;
  const bool talking_head =
      face != nullptr && !camera.frame && !camera.fit_box && face->hairline_y > face->chin_y;
  if (talking_head) {
    // The picture's half height at the face, in model units: chin to hairline is `fill`
    // of the height, unless the head's width needs more.
    const bool bust = camera.view == View::kBust;
    const float fill = bust ? 0.5f : 0.75f;
    const float eyes_from_top = bust ? 0.36f : 0.44f;
    const float tan_full = std::tan(fov / 2);
    float half_h = (face->hairline_y - face->chin_y) / fill / 2;
    half_h = std::max(half_h, 1.08f * face->half_width / aspect);
    // The eyes' height on the picture, in normalised device units (+1 the top).
    const float eyes_ndc = 1 - 2 * eyes_from_top;
    center = {face->eyes[0], face->eyes[1] - eyes_ndc * half_h, face->centre_z};
    distance = std::max(face->eyes[2] - face->centre_z, 0.0f) + half_h / tan_full;
  } else {
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3f c = {corner & 1 ? half[0] : -half[0], corner & 2 ? half[1] : -half[1],
                       corner & 4 ? half[2] : -half[2]};
      const float need =
          dot(c, back) + std::max(std::fabs(dot(c, right)) / tan_h, std::fabs(dot(c, up)) / tan_v);
      distance = std::max(distance, need);
    }
  }
  distance /= std::max(camera.zoom, 1e-3f);
  const Vec3f eye = {center[0] + back[0] * distance, center[1] + back[1] * distance,
                     center[2] + back[2] * distance};

  CameraMatrices m;
  m.flip_y = flip_y;
  m.eye = eye;
  m.box_diagonal = 2 * radius;
  // Rows of the view matrix: right, up, back (the camera looks along -back).
  const Vec3f rows[3] = {right, up, back};
  for (int r = 0; r < 3; ++r) {
    m.view[0 + r] = rows[r][0];
    m.view[4 + r] = rows[r][1];
    m.view[8 + r] = rows[r][2];
    m.view[12 + r] = -dot(rows[r], eye);
  }
  m.view[15] = 1;

  // The box about the orbit's centre: the near and far planes hold all of it.
  const Vec3f off = box_center - center;
  const float reach = radius + norm(off);
  const float near_plane = std::max(distance - 1.5f * reach, 0.01f * distance);
  const float far_plane = distance + 2.0f * reach;
  const float f = 1.0f / std::tan(fov / 2);
  m.proj[0] = f / aspect;
  m.proj[5] = flip_y ? -f : f;
  m.proj[10] = (far_plane + near_plane) / (near_plane - far_plane);
  m.proj[11] = -1;
  m.proj[14] = 2 * far_plane * near_plane / (near_plane - far_plane);
  return m;
}

ScreenPoint project(const CameraMatrices& cam, const std::array<float, 3>& p, float bias, int width,
                    int height) {
  const auto& v = cam.view;
  Vec3f q = {v[0] * p[0] + v[4] * p[1] + v[8] * p[2] + v[12],
             v[1] * p[0] + v[5] * p[1] + v[9] * p[2] + v[13],
             v[2] * p[0] + v[6] * p[1] + v[10] * p[2] + v[14]};
  const Vec3f toward = normalized(-q);
  q = q + toward * bias;
  const auto& m = cam.proj;
  const float w = -q[2];
  ScreenPoint s;
  s.in_front = w > 0;
  if (!s.in_front) {
    return s;
  }
  const float ndc_x = m[0] * q[0] / w;
  const float ndc_y = std::fabs(m[5]) * q[1] / w;  // the picture's up, whatever the flip
  s.z = (m[10] * q[2] + m[14]) / w;
  s.x = (ndc_x * 0.5f + 0.5f) * static_cast<float>(width);
  s.y = (0.5f - ndc_y * 0.5f) * static_cast<float>(height);
  return s;
}

bool occluded(const CameraMatrices& cam, const std::array<float, 3>& p, float bias,
              std::span<const float> positions, std::span<const uint32_t> triangles) {
  const Vec3f to_eye = normalized(cam.eye - p);
  const Vec3f target = p + to_eye * bias;
  const Vec3f dir = target - cam.eye;  // the segment is eye + t * dir, t in (0, 1)
  const size_t nv = positions.size() / 3;
  // Moller-Trumbore ray-triangle intersection.
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    if (triangles[t] >= nv || triangles[t + 1] >= nv || triangles[t + 2] >= nv) {
      continue;
    }
    const Vec3f a = face::vertex<float>(positions, triangles[t]);
    const Vec3f e1 = face::vertex<float>(positions, triangles[t + 1]) - a;
    const Vec3f e2 = face::vertex<float>(positions, triangles[t + 2]) - a;
    const Vec3f h = cross(dir, e2);
    const float det = dot(e1, h);
    if (std::fabs(det) < 1e-12f) {
      continue;
    }
    const float inv = 1.0f / det;
    const Vec3f s = cam.eye - a;
    const float u = dot(s, h) * inv;
    if (u < 0.0f || u > 1.0f) {
      continue;
    }
    const Vec3f q = cross(s, e1);
    const float v = dot(dir, q) * inv;
    if (v < 0.0f || u + v > 1.0f) {
      continue;
    }
    const float along = dot(e2, q) * inv;
    if (along > 0.0f && along < 1.0f) {
      return true;
    }
  }
  return false;
}

}  // namespace m4face::render::detail
