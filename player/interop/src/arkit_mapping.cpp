// The standard ARKit -> FAP table: per shape, the low-level FAP values (FAP units) at
// weight 1. Written from Apple's definitions of the shapes (ARFaceAnchor.BlendShapeLocation)
// and the muscles that make them, on a face of ordinary proportions (MNS0 about 18 mm,
// MW0 about 50 mm, ENS0 about 30 mm, ES0 about 62 mm, IRISD0 about 11 mm; 1 FAP unit is
// 1/1024 of these, 1 AU 1e-5 rad). The magnitudes are those of a full, natural movement,
// kept inside the FAPs' default ranges so that the bitstream can carry them.
//
// Only the face's left rows are written out; the right rows are their mirror images
// (mirror_row: the l/r counterpart FAP with the same value, since MPEG-4 gives both
// sides of a pair an outward or upward positive direction, except eyeball yaw, FAPs
// 23/24, which are both positive to the face's left, and the unpaired horizontal FAPs 15,
// 43 and 64, whose sign flips).
#include <utility>

#include "m4face/interop/arkit.h"

namespace m4face::interop {
namespace {

using Row = std::array<double, fapu::kNumFaps>;
using Entries = std::initializer_list<std::pair<int, double>>;

Row row(Entries e) {
  Row r{};
  for (auto [fap, v] : e) r[static_cast<size_t>(fap - 1)] = v;
  return r;
}

Row mirror_row(const Row& in) {
  Row out{};
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    const double v = in[static_cast<size_t>(fap - 1)];
    if (v == 0) continue;
    int to = fapu::lr_counterpart(fap);
    double sign = 1;
    if (fap == 23 || fap == 24) sign = -1;
    if (to == 0) {
      to = fap;
      if (fap == 15 || fap == 43 || fap == 64) sign = -1;
    }
    out[static_cast<size_t>(to - 1)] += sign * v;
  }
  return out;
}

}  // namespace

ArkitMapping ArkitMapping::standard() {
  ArkitMapping m;
  auto set = [&m](std::string_view name, const Row& r) {
    m.shapes_[static_cast<size_t>(*arkit_channel(name))] = r;
  };
  auto pair = [&](std::string_view left, std::string_view right, const Row& r) {
    set(left, r);
    set(right, mirror_row(r));
  };
  // --- Eyes -------------------------------------------------------------------------
  // Blink: orbicularis oculi closes the upper lid over the iris (travel about one iris
  // diameter, a little more so the lids meet) and lifts the lower lid slightly.
  pair("EyeBlinkLeft", "EyeBlinkRight", row({{19, 1100}, {21, 150}}));
  // Gaze: about 20 degrees down, 18 up, 25 in and out (ARKit's look shapes saturate
  // well before the eye's mechanical limit); the upper lid follows the eye a little.
  pair("EyeLookDownLeft", "EyeLookDownRight", row({{25, 35000}, {19, 150}}));
  pair("EyeLookUpLeft", "EyeLookUpRight", row({{25, -30000}, {19, -120}, {21, -40}}));
  // In = towards the nose, for the left eye the face's right (FAP 23 is positive left).
  pair("EyeLookInLeft", "EyeLookInRight", row({{23, -44000}}));
  pair("EyeLookOutLeft", "EyeLookOutRight", row({{23, 44000}}));
  // Squint: the lower lid rises and the upper lid comes down a little (orbicularis,
  // palpebral part), without the cheek (that is CheekSquint).
  pair("EyeSquintLeft", "EyeSquintRight", row({{19, 220}, {21, 300}}));
  // Wide: levator palpebrae lifts the upper lid, the lower lid drops a little, and the
  // frontalis pulls the brow slightly with it.
  pair("EyeWideLeft", "EyeWideRight", row({{19, -380}, {21, -60}, {31, 60}, {33, 80}}));
  // --- Jaw --------------------------------------------------------------------------
  // Protrusion of the mandible (lateral pterygoids), the lower lip carried forward.
  set("JawForward", row({{14, 400}, {16, 120}}));
  // Lateral shift towards the face's left (FAP 15 is positive to the right).
  pair("JawLeft", "JawRight", row({{15, -300}}));
  // Open: the chin drops about one mouth-nose distance; the lower lip, chin and teeth
  // follow the jaw in the player (a lip FAP that lowers the lip less than the jaw does
  // leaves it there: docs/method.md §4, "Jaw and lower lip"), so the lips need no FAPs of
  // their own.
  set("JawOpen", row({{3, 1000}}));
  // --- Mouth ------------------------------------------------------------------------
  // Close: the lips meet while the jaw is open (used with JawOpen): the upper lip comes
  // down and the lower lip rises against the open jaw.
  set("MouthClose", row({{4, 250},
                         {5, 650},
                         {8, 200},
                         {9, 200},
                         {10, 500},
                         {11, 500},
                         {51, 200},
                         {52, 600},
                         {55, 150},
                         {56, 150},
                         {57, 450},
                         {58, 450}}));
  // Funnel ("oo" with open lips): orbicularis oris draws the corners in, the lips flare
  // forward and part a little.
  set("MouthFunnel", row({{6, -220},
                          {7, -220},
                          {53, -250},
                          {54, -250},
                          {16, 300},
                          {17, 300},
                          {4, -120},
                          {5, -150},
                          {51, -100},
                          {52, -120}}));
  // Pucker (kiss): the corners further in, the lips pushed forward and closed.
  set("MouthPucker",
      row({{6, -330}, {7, -330}, {53, -380}, {54, -380}, {16, 420}, {17, 420}, {4, 40}, {5, 40}}));
  // The whole mouth shifted towards the face's left: the left corner out, the right in.
  pair("MouthLeft", "MouthRight", row({{6, 200}, {7, -200}, {53, 200}, {54, -200}}));
  // Smile (zygomaticus major): the corner up and out, about 8 mm each way in a full
  // smile, the cheek lifted.
  pair("MouthSmileLeft", "MouthSmileRight",
       row({{12, 440}, {59, 470}, {6, 170}, {53, 180}, {41, 200}}));
  // Frown (depressor anguli oris): the corner pulled down.
  pair("MouthFrownLeft", "MouthFrownRight", row({{12, -280}, {59, -300}}));
  // Dimple (buccinator): the corner drawn back and out, barely up, the cheek drawn in
  // against the teeth.
  pair("MouthDimpleLeft", "MouthDimpleRight",
       row({{6, 150}, {53, 160}, {12, 40}, {59, 40}, {39, -120}}));
  // Stretch (risorius, platysma): the corner pulled out and down, the lower lip with it.
  pair("MouthStretchLeft", "MouthStretchRight",
       row({{6, 200}, {53, 220}, {12, -120}, {59, -130}, {10, -100}, {57, -120}}));
  // Roll lower: the lower lip turns in over the teeth: its outer contour rises and goes
  // back.
  set("MouthRollLower",
      row({{52, 320}, {57, 260}, {58, 260}, {5, 120}, {10, 120}, {11, 120}, {16, -300}}));
  // Roll upper: the same for the upper lip.
  set("MouthRollUpper",
      row({{51, 300}, {55, 240}, {56, 240}, {4, 100}, {8, 100}, {9, 100}, {17, -300}}));
  // Shrug lower (mentalis): the chin boss rises and pushes the lower lip up and out.
  set("MouthShrugLower", row({{18, 300}, {52, 250}, {5, 150}, {16, 150}}));
  // Shrug upper: the upper lip raised and pushed out.
  set("MouthShrugUpper", row({{51, -200}, {4, -100}, {17, 150}}));
  // Press: the lips pressed together on one side (they thin and the corner widens).
  pair("MouthPressLeft", "MouthPressRight",
       row({{8, 120}, {10, 150}, {55, 90}, {57, 110}, {6, 50}}));
  // Lower lip down on one side (depressor labii inferioris).
  pair("MouthLowerDownLeft", "MouthLowerDownRight",
       row({{10, -350}, {57, -370}, {5, -100}, {52, -110}}));
  // Upper lip up on one side (levator labii superioris).
  pair("MouthUpperUpLeft", "MouthUpperUpRight", row({{8, -300}, {55, -320}, {4, -80}, {51, -90}}));
  // --- Brows ------------------------------------------------------------------------
  // Down (corrugator, procerus, depressor supercilii): the brow lowers, most at its
  // outer part, and draws in towards the nose (FAP 37 is positive to the face's right).
  pair("BrowDownLeft", "BrowDownRight", row({{31, -150}, {33, -250}, {35, -300}, {37, 150}}));
  // Inner up (frontalis, medial part): both inner brows rise.
  set("BrowInnerUp", row({{31, 350}, {32, 350}, {33, 120}, {34, 120}}));
  // Outer up (frontalis, lateral part).
  pair("BrowOuterUpLeft", "BrowOuterUpRight", row({{35, 350}, {33, 200}}));
  // --- Cheeks, nose, tongue ---------------------------------------------------------
  // Puff: air pushes both cheeks out; the lips close and push forward a little.
  set("CheekPuff", row({{39, 400}, {40, 400}, {16, 100}, {17, 100}}));
  // Cheek squint (orbicularis oculi, orbital part): the cheek rises under the eye and
  // pushes the lower lid up.
  pair("CheekSquintLeft", "CheekSquintRight", row({{41, 300}, {21, 100}}));
  // Sneer (levator labii superioris alaeque nasi): the nostril wing rises and widens, the
  // upper lip beside it rises, the inner brow comes down.
  pair("NoseSneerLeft", "NoseSneerRight", row({{61, 150}, {8, -80}, {55, -80}, {31, -120}}));
  // Tongue out: the tip pushed forward past the lips.
  set("TongueOut", row({{45, 500}, {44, 40}}));

  // Rotations: Live Link Face writes radians; MPEG-4's AU is 1e-5 rad. HeadYaw positive
  // turns the face to its left (FAP 49), HeadPitch positive down (FAP 48), HeadRoll
  // positive tilts the top of the head to its right (FAP 50), the eyes as FAPs 23-26.
  // MPEG-4 has no eye roll: those columns are ignored.
  const std::array<RotationMap, kNumArkitRotations> rot = {{
      {49, 1e5},
      {48, 1e5},
      {50, 1e5},  // head yaw, pitch, roll
      {23, 1e5},
      {25, 1e5},
      {0, 1e5},  // left eye yaw, pitch, roll
      {24, 1e5},
      {26, 1e5},
      {0, 1e5},  // right eye
  }};
  m.rotations_ = rot;
  m.prepare();
  return m;
}

}  // namespace m4face::interop
