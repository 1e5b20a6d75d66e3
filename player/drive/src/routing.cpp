// Routing of FAPs 3-68 derived from the FAP table (spec §1.2). Only the choice of target
// per FAP is written here; feature point, direction, unit and uni/bidirectionality come
// from fapu::fap_table().
#include "m4face/drive/routing.h"

#include <cassert>

namespace m4face::drive {
namespace {

using fapu::Direction;

std::array<double, 3> translation_axis(Direction d) {
  switch (d) {
    case Direction::kUp:
      return {0, 1, 0};
    case Direction::kDown:
      return {0, -1, 0};
    case Direction::kLeft:
      return {1, 0, 0};
    case Direction::kRight:
      return {-1, 0, 0};
    case Direction::kForward:
      return {0, 0, 1};
    default:
      return {0, 0, 0};
  }
}

// The rigid or special target of a FAP, or kPoint.
Target target_of(int f) {
  switch (f) {
    case 3:
      return Target::kJawOpen;
    case 14:
      return Target::kJawThrust;
    case 15:
      return Target::kJawShift;
    case 19:
    case 20:
      return Target::kUpperLid;
    case 21:
    case 22:
      return Target::kLowerLid;
    case 23:
    case 24:
      return Target::kEyeYaw;
    case 25:
    case 26:
      return Target::kEyePitch;
    case 27:
    case 28:
      return Target::kEyeThrust;
    case 29:
    case 30:
      return Target::kPupil;
    case 47:
      return Target::kTongueRoll;
    case 48:
      return Target::kHeadPitch;
    case 49:
      return Target::kHeadYaw;
    case 50:
      return Target::kHeadRoll;
    default:
      return Target::kPoint;
  }
}

// Left/right side of eyelid and eyeball FAPs: odd numbers are the face's left (19 close_t_l,
// 21 close_b_l, 23 yaw_l, ...).
int side_of(int f, Target t) {
  switch (t) {
    case Target::kUpperLid:
    case Target::kLowerLid:
    case Target::kEyeYaw:
    case Target::kEyePitch:
    case Target::kEyeThrust:
    case Target::kPupil:
      return (f % 2 == 1) ? 0 : 1;
    default:
      return -1;
  }
}

std::array<double, 3> rotation_axis(const fapu::FapInfo& info, Target t) {
  switch (t) {
    case Target::kEyeYaw:
    case Target::kHeadYaw:
      return info.positive == Direction::kLeft ? std::array<double, 3>{0, 1, 0}
                                               : std::array<double, 3>{0, -1, 0};
    case Target::kEyePitch:
    case Target::kHeadPitch:
      return info.positive == Direction::kDown ? std::array<double, 3>{1, 0, 0}
                                               : std::array<double, 3>{-1, 0, 0};
    case Target::kHeadRoll:
      return info.positive == Direction::kRight ? std::array<double, 3>{0, 0, 1}
                                                : std::array<double, 3>{0, 0, -1};
    case Target::kTongueRoll:
      return {0, 0, 1};
    default:
      return {0, 0, 0};
  }
}

RoutingTable build() {
  RoutingTable table{};
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const fapu::FapInfo& info = fapu::fap(f);
    Route& r = table[f - 1];
    r.fap = f;
    r.target = target_of(f);
    r.side = side_of(f, r.target);
    r.unit = info.unit;
    r.unidirectional = info.unidirectional;
    r.feature_point = info.feature_point.empty()
                          ? -1
                          : fapu::feature_point_index(info.feature_point).value_or(-1);
    switch (info.motion) {
      case fapu::Motion::kRotate:
        r.axis = rotation_axis(info, r.target);
        break;
      case fapu::Motion::kScale:
        r.axis = {0, 0, 0};
        break;
      default:
        r.axis = translation_axis(info.positive);
        break;
    }
    assert(r.feature_point >= 0);
  }
  return table;
}

}  // namespace

std::string_view target_name(Target t) {
  switch (t) {
    case Target::kPoint:
      return "point";
    case Target::kJawOpen:
      return "jaw_open";
    case Target::kJawThrust:
      return "jaw_thrust";
    case Target::kJawShift:
      return "jaw_shift";
    case Target::kUpperLid:
      return "upper_lid_close";
    case Target::kLowerLid:
      return "lower_lid_close";
    case Target::kEyeYaw:
      return "eye_yaw";
    case Target::kEyePitch:
      return "eye_pitch";
    case Target::kEyeThrust:
      return "eye_thrust";
    case Target::kPupil:
      return "pupil_scale";
    case Target::kHeadPitch:
      return "head_pitch";
    case Target::kHeadYaw:
      return "head_yaw";
    case Target::kHeadRoll:
      return "head_roll";
    case Target::kTongueRoll:
      return "tongue_roll";
  }
  return "?";
}

std::array<double, 3> target_field_axis(Target t) {
  switch (t) {
    case Target::kJawOpen:
    case Target::kUpperLid:
      return {0, -1, 0};
    case Target::kLowerLid:
      return {0, 1, 0};
    case Target::kJawThrust:
    case Target::kEyeThrust:
      return {0, 0, 1};
    case Target::kJawShift:
      return {1, 0, 0};
    case Target::kEyeYaw:
    case Target::kHeadYaw:
      return {0, 1, 0};
    case Target::kEyePitch:
    case Target::kHeadPitch:
      return {1, 0, 0};
    case Target::kHeadRoll:
    case Target::kTongueRoll:
      return {0, 0, 1};
    default:
      return {0, 0, 0};
  }
}

const RoutingTable& standard_routing() {
  static const RoutingTable table = build();
  return table;
}

double standard_range(int fap) {
  const fapu::FapInfo& info = fapu::fap(fap);
  if (fap == 47) return 300.0 * info.qp;
  if (info.motion == fapu::Motion::kRotate) return static_cast<double>(info.i_max) * info.qp;
  return info.i_max;
}

double physical_amount(const Route& route, double value, const fapu::Fapus& fapus) {
  if (route.unidirectional && value < 0) return 0;
  return value * fapus.get(route.unit);
}

}  // namespace m4face::drive
