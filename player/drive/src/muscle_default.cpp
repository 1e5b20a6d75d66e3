// The default muscle set of a face and the six built-in muscle expressions (muscles.h).
//
// Every muscle is placed from the face's own feature points and FAPUs, so it fits any face
// that loads: a point is "feature point + offset", the offset's x and z in units of ES0
// (eye separation) and its y in units of ENS0 (eye-nose separation); x is mirrored for
// the right side. Left_ is the face's own left (+x in MPEG-4's frame). Waters' data has
// his Left_ muscles at negative x (his model faces the other way); m4face does not
// copy his coordinates, only his names, muscle list and the roles of the muscles.
//
// A linear muscle's fall-off start Rs is its length |I - O| (the insertion is where the
// pull is strongest, Waters' layout) and its fall-off finish Rf = Rs + reach, reach in ES0.
// Anatomy from Gray's Anatomy (facial muscles) and Waters 1987 ("A muscle model for
// animating three-dimensional facial expression", SIGGRAPH '87); Waters'
// Secondary_Frontalis has no anatomical name in his paper: it is read here as the brow
// depressors (procerus and depressor supercilii), which his anger expression needs.
#include <cmath>

#include "m4face/drive/muscles.h"
#include "m4face/face/vec3.h"
#include "m4face/fapu/tables.h"

namespace m4face::drive {
namespace {

struct Offset {
  double x = 0, y = 0, z = 0;  // x, z in ES0; y in ENS0
};

// A point relative to one feature point, or the midpoint of two.
struct Anchor {
  const char* left;             // the face's left side (or a centre point)
  const char* right;            // its mirror ("" for a centre point: x of the offset is mirrored)
  const char* left2 = nullptr;  // optional second point: the anchor is the midpoint
  const char* right2 = nullptr;
  Offset off;
};

struct LinearSpec {
  const char* name;  // without the side prefix
  Anchor o, i;
  double alpha_deg;
  double reach;  // Rf - Rs, in ES0
  double tension;
  MuscleLip lip = MuscleLip::kBoth;  // the lip muscles act on their own lip only
};

class Builder {
 public:
  explicit Builder(const face::FaceModel& f) : f_(f) {
    es_ = f.fapus.es * 1024;
    ens_ = f.fapus.ens * 1024;
  }
  Result<Vec3> fp(const char* name) const {
    const face::FeaturePoint* p = f_.feature_point(name);
    if (!p || !p->present)
      return make_error(ErrorKind::kMissing,
                        std::string("the default muscle set needs feature point ") + name,
                        Location{{}, -1, -1, -1, name});
    return Vec3{p->position.x, p->position.y, p->position.z};
  }
  Result<Vec3> anchor(const Anchor& a, int side) const {
    const bool right = side < 0;
    const char* n1 = right && *a.right ? a.right : a.left;
    auto p = fp(n1);
    if (!p) return p;
    Vec3 v = *p;
    if (a.left2) {
      const char* n2 = right && *a.right2 ? a.right2 : a.left2;
      auto q = fp(n2);
      if (!q) return q;
      for (size_t k = 0; k < 3; ++k) v[k] = 0.5 * (v[k] + (*q)[k]);
    }
    v[0] += side * a.off.x * es_;
    v[1] += a.off.y * ens_;
    v[2] += a.off.z * es_;
    return v;
  }
  double es() const { return es_; }
  double ens() const { return ens_; }

 private:
  const face::FaceModel& f_;
  double es_ = 0, ens_ = 0;
};

// The linear muscles, left side; the right side mirrors them.
const LinearSpec kLinear[] = {
    // Zygomatic major: from the zygomatic bone, lateral to and above the cheek bone point,
    // to the modiolus at the lip corner; draws the corner up and back (the smile).
    {"Zygomatic_Major",
     {"5.3", "5.4", nullptr, nullptr, {0.15, 0.05, -0.25}},
     {"8.3", "8.4", nullptr, nullptr, {}},
     30,
     0.4,
     1,
     MuscleLip::kUpper},
    // Depressor anguli oris: from the oblique line of the mandible, below and lateral to
    // the chin corner, to the modiolus; draws the lip corner down (sadness).
    {"Angular_Depressor",
     {"2.11", "2.12", nullptr, nullptr, {0.25, -0.15, -0.1}},
     {"8.3", "8.4", nullptr, nullptr, {}},
     22,
     0.2,
     1},
    // Frontalis, medial part: from the galea aponeurotica at the hairline to the skin
    // above the inner brow; raises the inner brow (sadness, fear, surprise).
    {"Frontalis_Inner",
     {"4.1", "4.2", nullptr, nullptr, {0, 0.9, -0.3}},
     {"4.1", "4.2", nullptr, nullptr, {0, 0.1, 0}},
     30,
     0.2,
     1},
    // Frontalis, middle part: the same over the highest point of the brow.
    {"Frontalis_Major",
     {"4.3", "4.4", nullptr, nullptr, {0, 0.9, -0.3}},
     {"4.3", "4.4", nullptr, nullptr, {0, 0.1, 0}},
     30,
     0.2,
     1},
    // Frontalis, lateral part: the same over the outer brow.
    {"Frontalis_Outer",
     {"4.5", "4.6", nullptr, nullptr, {-0.05, 0.8, -0.25}},
     {"4.5", "4.6", nullptr, nullptr, {0, 0.1, 0}},
     30,
     0.2,
     1},
    // Levator labii superioris alaeque nasi: from the frontal process of the maxilla
    // beside the nasal bone to the nasal ala and the upper lip; raises the upper lip and
    // flares the nostril (disgust).
    {"Labi_Nasi",
     {"9.7", "9.6", nullptr, nullptr, {0.1, -0.15, -0.15}},
     {"8.5", "8.6", "2.6", "2.7", {0, 0.06, 0}},
     20,
     0.25,
     1,
     MuscleLip::kUpper},
    // Its medial slip, to the upper lip beside the philtrum.
    {"Inner_Labi_Nasi",
     {"9.7", "9.6", nullptr, nullptr, {-0.02, -0.2, -0.1}},
     {"8.1", "", "2.2", "", {0.12, 0.06, 0}},
     20,
     0.2,
     1,
     MuscleLip::kUpper},
    // Corrugator supercilii: from the medial end of the superciliary arch (near the
    // glabella) to the skin above the middle of the brow; draws the brow medially and
    // down (anger, the frown).
    {"Lateral_Corigator",
     {"4.1", "4.2", nullptr, nullptr, {-0.22, -0.12, -0.15}},
     {"4.1", "4.2", "4.3", "4.4", {}},
     35,
     0.25,
     1},
    // Waters' secondary frontalis, read as the brow depressors (procerus, depressor
    // supercilii): from the nasal bone to the inner brow; lowers it (anger, disgust).
    {"Secondary_Frontalis",
     {"9.7", "9.6", nullptr, nullptr, {-0.02, -0.05, -0.1}},
     {"4.1", "4.2", nullptr, nullptr, {}},
     25,
     0.15,
     1},
    // Risorius: from the parotid fascia over the masseter to the modiolus; draws the
    // lip corner straight back (fear, the stretched mouth).
    {"Risorius",
     {"8.3", "8.4", nullptr, nullptr, {0.5, -0.05, -0.45}},
     {"8.3", "8.4", nullptr, nullptr, {}},
     25,
     0.25,
     1},
    // Depressor labii inferioris: from the mandible between the symphysis and the mental
    // foramen to the lower lip; draws the lower lip down and out (fear, disgust).
    {"Depressor_Labii_Inferioris",
     {"2.11", "2.12", nullptr, nullptr, {0.05, -0.05, -0.05}},
     {"8.7", "8.8", "2.8", "2.9", {}},
     25,
     0.2,
     1,
     MuscleLip::kLower},
    // Levator labii superioris: from the infraorbital margin above the infraorbital
    // foramen to the upper lip between its middle and the corner (disgust, sneer).
    {"Levator_Labii_Superioris",
     {"3.3", "3.4", nullptr, nullptr, {-0.02, -0.28, -0.05}},
     {"8.5", "8.6", "2.4", "2.5", {0, 0.05, 0}},
     20,
     0.2,
     1,
     MuscleLip::kUpper},
    // Mentalis: from the incisive fossa of the mandible to the skin of the chin; raises
    // and wrinkles the chin and pushes the lower lip up (sadness, doubt).
    {"Mentalis",
     {"2.10", "", nullptr, nullptr, {0.06, 0.25, -0.1}},
     {"2.10", "", nullptr, nullptr, {0.06, -0.05, 0}},
     40,
     0.15,
     1,
     MuscleLip::kLower},
};

}  // namespace

Result<MuscleSet> default_muscle_set(const face::FaceModel& face) {
  Builder b(face);
  if (!(b.es() > 0 && b.ens() > 0))
    return make_error(ErrorKind::kInvalid, "the face's ES and ENS FAPUs must be positive");
  MuscleSet set;
  for (const LinearSpec& s : kLinear) {
    for (int side : {1, -1}) {
      Muscle m;
      m.name = std::string(side > 0 ? "Left_" : "Right_") + s.name;
      m.kind = MuscleKind::kLinear;
      auto o = b.anchor(s.o, side);
      if (!o) return o.error();
      auto i = b.anchor(s.i, side);
      if (!i) return i.error();
      m.attachment = *o;
      m.insertion = *i;
      m.zone_angle_deg = s.alpha_deg;
      m.falloff_start = face::distance(m.insertion, m.attachment);
      m.falloff_finish = m.falloff_start + s.reach * b.es();
      m.tension = s.tension;
      m.lip = s.lip;
      set.muscles.push_back(m);
    }
  }
  // Orbicularis oris: the sphincter of the mouth, around the lips; draws them in towards
  // the mouth's centre and, contracting harder, pushes them forward (pursing, "oo").
  {
    auto c1 = b.fp("8.1"), c2 = b.fp("8.2"), l = b.fp("8.3"), r = b.fp("8.4");
    if (!c1) return c1.error();
    if (!c2) return c2.error();
    if (!l) return l.error();
    if (!r) return r.error();
    Muscle m;
    m.name = "Orbicularis_Oris";
    m.kind = MuscleKind::kSphincter;
    const double half_w = 0.5 * ((*l)[0] - (*r)[0]), half_h = 0.5 * std::fabs((*c1)[1] - (*c2)[1]);
    m.attachment = {0.5 * ((*l)[0] + (*r)[0]), 0.5 * ((*c1)[1] + (*c2)[1]),
                    0.5 * ((*c1)[2] + (*c2)[2]) - 0.15 * b.es()};
    m.insertion = m.attachment;
    m.semi_axes = {half_w + 0.2 * b.es(), half_h + 0.25 * b.ens(), 0.4 * b.es()};
    m.falloff_start = 0.5;
    m.falloff_finish = 1;
    m.purse = 0.3 * face.fapus.mns * 1024;
    set.muscles.push_back(m);
  }
  // Orbicularis oculi: the sphincter around each eye (palpebral and orbital parts);
  // narrows the eye from above and below and lowers the brow a little (squint, the
  // Duchenne smile).
  for (int side : {1, -1}) {
    auto c = b.fp(side > 0 ? "3.5" : "3.6");
    if (!c) return c.error();
    Muscle m;
    m.name = side > 0 ? "Left_Orbicularis_Oculi" : "Right_Orbicularis_Oculi";
    m.kind = MuscleKind::kSphincter;
    m.attachment = {(*c)[0], (*c)[1], (*c)[2] + 0.05 * b.es()};
    m.insertion = m.attachment;
    m.semi_axes = {0.5 * b.es(), 0.65 * b.ens(), 0.45 * b.es()};
    m.falloff_start = 0.35;
    m.falloff_finish = 1;
    m.tension = 2;
    set.muscles.push_back(m);
  }
  // The jaw: a rigid rotation about the hinge (the engine's), c = 1 lowers the chin by
  // MNS0.
  {
    Muscle m;
    m.name = "Jaw";
    m.kind = MuscleKind::kJaw;
    m.tension = face.fapus.mns * 1024;
    if (!(m.tension > 0))
      return make_error(ErrorKind::kInvalid, "the face's MNS FAPU must be positive");
    set.muscles.push_back(m);
  }
  return set;
}

namespace {

MuscleExpression both(std::string name,
                      std::initializer_list<std::pair<const char*, double>> pairs) {
  MuscleExpression e;
  e.name = std::move(name);
  for (const auto& [muscle, a] : pairs) {
    const std::string m = muscle;
    if (m == "Orbicularis_Oris" || m == "Jaw") {
      e.activations.emplace_back(m, a);
    } else {
      e.activations.emplace_back("Left_" + m, a);
      e.activations.emplace_back("Right_" + m, a);
    }
  }
  return e;
}

}  // namespace

const MuscleExpressions& builtin_expressions() {
  // Written from the FACS action units of the six basic expressions (Ekman & Friesen) and
  // the muscles that produce them; the activations are symmetric.
  static const MuscleExpressions table = [] {
    MuscleExpressions t;
    // AU 6 + 12 (+ 25): cheek raiser (orbicularis oculi), lip corner puller (zygomatic
    // major), a little risorius and a slightly parted mouth.
    t.expressions.push_back(both(
        "happiness",
        {{"Zygomatic_Major", 1.0}, {"Risorius", 0.3}, {"Orbicularis_Oculi", 0.4}, {"Jaw", 0.08}}));
    // AU 4 + 5 + 7 + 23: brow lowerer (corrugator, the brow depressors), lids tightened,
    // lips pressed (orbicularis oris), a little nasal flare.
    t.expressions.push_back(both("anger", {{"Lateral_Corigator", 2.0},
                                           {"Secondary_Frontalis", 1.8},
                                           {"Orbicularis_Oris", 0.2},
                                           {"Orbicularis_Oculi", 0.3},
                                           {"Labi_Nasi", 0.1}}));
    // AU 1 + 2 + 5 + 26: inner and outer brow raisers (frontalis), jaw drop.
    t.expressions.push_back(both("surprise", {{"Frontalis_Inner", 1.0},
                                              {"Frontalis_Major", 1.0},
                                              {"Frontalis_Outer", 0.8},
                                              {"Jaw", 0.6}}));
    // AU 1 + 4 + 15 + 17: inner brow raiser with the corrugator (the oblique brow), lip
    // corner depressor, chin raiser (mentalis).
    t.expressions.push_back(both("sadness", {{"Frontalis_Inner", 1.4},
                                             {"Lateral_Corigator", 0.6},
                                             {"Angular_Depressor", 0.7},
                                             {"Mentalis", 0.4}}));
    // AU 1 + 2 + 4 + 20 + 26: brows raised and drawn together, lips stretched (risorius),
    // lower lip down, jaw a little open.
    t.expressions.push_back(both("fear", {{"Frontalis_Inner", 1.0},
                                          {"Frontalis_Major", 0.6},
                                          {"Lateral_Corigator", 0.6},
                                          {"Risorius", 0.8},
                                          {"Depressor_Labii_Inferioris", 0.2},
                                          {"Jaw", 0.1}}));
    // AU 9 + 10 + 15/16 + 17: nose wrinkler and upper lip raisers (the levators), brow
    // lowered, lower lip down, chin raised.
    t.expressions.push_back(both("disgust", {{"Labi_Nasi", 0.2},
                                             {"Inner_Labi_Nasi", 0.12},
                                             {"Levator_Labii_Superioris", 0.15},
                                             {"Secondary_Frontalis", 0.8},
                                             {"Lateral_Corigator", 0.4},
                                             {"Depressor_Labii_Inferioris", 0.3},
                                             {"Mentalis", 0.3}}));
    return t;
  }();
  return table;
}

int fap_expression_number(std::string_view name) {
  const MuscleExpressions& t = builtin_expressions();
  const int i = t.find(name);
  if (i < 0) return 0;
  // spec §4.2: 1 joy, 2 sadness, 3 anger, 4 fear, 5 disgust, 6 surprise
  static constexpr int kNumber[] = {1, 3, 6, 2, 4, 5};  // in builtin order
  return kNumber[i];
}

}  // namespace m4face::drive
