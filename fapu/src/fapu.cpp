// FAPU computation from feature points (spec §2). The definitions are [M] (recalled from
// the standard), consistent with every open implementation read: coordinate differences
// along the face's axes in the MPEG-4 frame, divided by 1024.
#include "m4face/fapu/fapu.h"

#include <string>

namespace m4face::fapu {
namespace {

struct Lookup {
  const FeaturePointSet& points;
  std::string missing;  // first missing point, with the FAPU that needs it
  const Point3* get(const char* name, const char* fapu_name) {
    auto i = feature_point_index(name);
    if (i && points[static_cast<size_t>(*i)]) return &*points[static_cast<size_t>(*i)];
    if (missing.empty())
      missing =
          std::string("feature point ") + name + " is missing; FAPU " + fapu_name + " needs it";
    return nullptr;
  }
};

}  // namespace

double Fapus::get(Unit u) const {
  switch (u) {
    case Unit::kIRISD:
      return irisd;
    case Unit::kES:
      return es;
    case Unit::kENS:
      return ens;
    case Unit::kMNS:
      return mns;
    case Unit::kMW:
      return mw;
    case Unit::kAU:
      return au;
    case Unit::kNone:
      return 0;
  }
  return 0;
}

Result<Fapus> compute_fapus(const FeaturePointSet& points) {
  Lookup fp{points, {}};
  // IRISD0: the eyelid distance of the neutral face; averaged over both eyes when both are
  // marked, either eye alone otherwise.
  const Point3* l_up = fp.get("3.1", "IRISD0");
  const Point3* l_lo = fp.get("3.3", "IRISD0");
  const Point3* r_up = fp.get("3.2", "IRISD0");
  const Point3* r_lo = fp.get("3.4", "IRISD0");
  double irisd0 = 0;
  if (l_up && l_lo && r_up && r_lo) {
    irisd0 = 0.5 * ((l_up->y - l_lo->y) + (r_up->y - r_lo->y));
    fp.missing.clear();
  } else if (l_up && l_lo) {
    irisd0 = l_up->y - l_lo->y;
    fp.missing.clear();
  } else if (r_up && r_lo) {
    irisd0 = r_up->y - r_lo->y;
    fp.missing.clear();
  }
  const Point3* pl = fp.get("3.5", "ES0");
  const Point3* pr = fp.get("3.6", "ES0");
  const Point3* nose = fp.get("9.15", "ENS0");
  const Point3* lip = fp.get("2.2", "MNS0");
  const Point3* ml = fp.get("8.3", "MW0");
  const Point3* mr = fp.get("8.4", "MW0");
  if (!fp.missing.empty()) return make_error(ErrorKind::kMissing, fp.missing);

  const double es0 = pl->x - pr->x;
  const double ens0 = 0.5 * (pl->y + pr->y) - nose->y;
  const double mns0 = nose->y - lip->y;
  const double mw0 = ml->x - mr->x;
  struct Named {
    const char* name;
    const char* def;
    double v;
  };
  for (const Named& n :
       {Named{"IRISD0", "3.1.y - 3.3.y", irisd0}, Named{"ES0", "3.5.x - 3.6.x", es0},
        Named{"ENS0", "3.5.y - 9.15.y", ens0}, Named{"MNS0", "9.15.y - 2.2.y", mns0},
        Named{"MW0", "8.3.x - 8.4.x", mw0}}) {
    if (!(n.v > 0))
      return make_error(ErrorKind::kInvalid,
                        std::string("FAPU ") + n.name + " = " + n.def + " = " +
                            std::to_string(n.v) +
                            " is not positive; is the face in MPEG-4's frame (y up, looking "
                            "along +z, its left on +x)?");
  }
  Fapus f;
  f.irisd = irisd0 / 1024.0;
  f.es = es0 / 1024.0;
  f.ens = ens0 / 1024.0;
  f.mns = mns0 / 1024.0;
  f.mw = mw0 / 1024.0;
  f.au = 1e-5;
  return f;
}

}  // namespace m4face::fapu
