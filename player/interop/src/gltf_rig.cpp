// The per-FAP glTF rig's targets and weight functions (see gltf_rig.h).
#include "gltf_rig.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <tuple>
#include <utility>

#include "m4face/deform/control_points.h"
#include "m4face/drive/routing.h"
#include "m4face/face/geometry.h"
#include "m4face/fapu/tables.h"

namespace m4face::interop::rig {
namespace {

using nlohmann::json;

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", x);
  return b;
}

std::string fap_name(int fap) {
  return std::string(fapu::fap(fap).name);
}

double fap_value(const drive::FapValues& x, int fap) {
  const double v = x.get(fap);
  return fapu::fap(fap).unidirectional ? std::max(v, 0.0) : v;
}

// The FAPs that translate active control point c, with its displacement per FAP unit
// along `axis` (0 x, 1 y) times `sign`, among those the rig has a target for.
std::vector<std::pair<int, double>> point_faps(Context& ctx, const std::vector<Target>& targets,
                                               size_t c, int axis, double sign) {
  const drive::MotionMapper& mapper = ctx.driver().mapper();
  std::vector<std::pair<int, double>> out;
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const drive::Route& r = mapper.routing()[static_cast<size_t>(f - 1)];
    if (!mapper.routable(f) || r.target != drive::Target::kPoint || r.feature_point < 0 ||
        mapper.control_of(r.feature_point) != static_cast<int32_t>(c))
      continue;
    const double a =
        sign * drive::physical_amount(r, 1.0, mapper.fapus()) * r.axis[static_cast<size_t>(axis)];
    if (std::fabs(a) > 0 && fap_target(targets, f)) out.emplace_back(f, a);
  }
  return out;
}

// deformer.cpp keep_lip_corners_apart in outward terms: the outer corner's and the inner
// corner's outward displacements o and i (before the rule), the neutral gap g; returns how
// far the rule moves the outer corner outward and the inner one inward.
std::pair<double, double> corner_push(double o, double i, double g) {
  const double deficit = i - o - 0.5 * g, h = 0.25 * g;
  if (deficit <= -h) return {0, 0};
  const double push = deficit >= h ? deficit : (deficit + h) * (deficit + h) / (4 * h);
  const double outer_in = std::max(0.0, -o), inner_out = std::max(0.0, i);
  const double cause = outer_in + inner_out;
  if (!(cause > 0)) return {0, 0};
  return {push * inner_out / cause, push * outer_in / cause};
}

}  // namespace

Context::Context(drive::Driver& driver, const std::vector<uint32_t>& morph_vertices,
                 double probe_units, double probe_au, double still)
    : driver_(driver),
      morph_(morph_vertices),
      index_(driver.face().vertex_count(), -1),
      probe_units_(probe_units),
      probe_au_(probe_au),
      still_(still),
      pos_(driver.face().vertex_count() * 3),
      nrm_(driver.face().vertex_count() * 3) {
  for (size_t j = 0; j < morph_.size(); ++j) index_[morph_[j]] = static_cast<int64_t>(j);
  driver_.apply(drive::FapValues{}, pos_, nrm_);
  base_p_ = pos_;
  base_n_ = nrm_;
  // The player's corrective shapes on the morph vertices, and their normal change: the
  // normals of the neutral face moved by the shape, less the neutral face's (the one
  // vertex-normal computation, face::smooth_normals, on both).
  const deform::Deformer& def = driver_.deformer();
  const face::FaceModel& f = driver_.face();
  const size_t m = morph_.size();
  std::vector<float> moved, n0(f.positions.size()), n1(f.positions.size());
  if (def.corrective_shape_count() > 0) face::smooth_normals(f.positions, f.triangles, n0);
  for (size_t i = 0; i < def.corrective_shape_count(); ++i) {
    const deform::CorrectiveShape cs = def.corrective_shape(i);
    Eigen::VectorXf shape = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(3 * m));
    Eigen::VectorXf nshape = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(3 * m));
    moved = f.positions;
    for (size_t e = 0; e < cs.vertices.size(); ++e)
      for (size_t c = 0; c < 3; ++c) moved[3 * size_t{cs.vertices[e]} + c] += cs.delta[3 * e + c];
    face::smooth_normals(moved, f.triangles, n1);
    for (size_t e = 0; e < cs.vertices.size(); ++e) {
      const int64_t j = morph_index(cs.vertices[e]);
      if (j < 0) continue;
      for (size_t c = 0; c < 3; ++c)
        shape[static_cast<Eigen::Index>(3 * j + c)] = cs.delta[3 * e + c];
    }
    // The normals change around the shape's vertices too (their one-ring).
    for (size_t j = 0; j < m; ++j)
      for (size_t c = 0; c < 3; ++c) {
        const size_t g = 3 * size_t{morph_[j]} + c;
        nshape[static_cast<Eigen::Index>(3 * j + c)] = n1[g] - n0[g];
      }
    corr_shape_.push_back(std::move(shape));
    corr_nshape_.push_back(std::move(nshape));
  }
}

double Context::probe(int fap) const {
  return fapu::fap(fap).unit == fapu::Unit::kAU ? probe_au_ : probe_units_;
}

void Context::response(const drive::FapValues& values, double per, Eigen::VectorXf& shape,
                       Eigen::VectorXf& nshape) {
  driver_.apply(values, pos_, nrm_);
  const size_t m = morph_.size();
  shape.resize(static_cast<Eigen::Index>(3 * m));
  nshape.resize(static_cast<Eigen::Index>(3 * m));
  for (size_t j = 0; j < m; ++j)
    for (size_t c = 0; c < 3; ++c) {
      const size_t g = morph_[j] * 3 + c;
      shape[static_cast<Eigen::Index>(3 * j + c)] =
          static_cast<float>((pos_[g] - base_p_[g]) / per);
      nshape[static_cast<Eigen::Index>(3 * j + c)] =
          static_cast<float>((nrm_[g] - base_n_[g]) / per);
    }
  const std::span<const double> w = driver_.deformer().corrective_weights();
  for (size_t i = 0; i < w.size() && i < corr_shape_.size(); ++i) {
    if (!(w[i] > 0)) continue;
    shape -= static_cast<float>(w[i] / per) * corr_shape_[i];
    nshape -= static_cast<float>(w[i] / per) * corr_nshape_[i];
  }
}

const Target* fap_target(const std::vector<Target>& targets, int fap) {
  for (const Target& t : targets)
    if (t.fap == fap) return &t;
  return nullptr;
}

void add_fap_targets(Context& ctx, std::vector<Target>& targets) {
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    if (f >= 48 && f <= 50) continue;  // the head node
    const double probe = ctx.probe(f);
    drive::FapValues v{};
    v.at(f) = probe;
    Target t;
    ctx.response(v, probe, t.shape, t.nshape);
    if (t.shape.cwiseAbs().maxCoeff() * probe <= ctx.still()) continue;  // the face ignores it
    t.name = fap_name(f);
    t.fap = f;
    const bool uni = fapu::fap(f).unidirectional;
    t.doc = {{"kind", "fap"}, {"faps", {f}}, {"formula", uni ? "max(" + t.name + ", 0)" : t.name}};
    t.weight = [f, uni](const drive::FapValues& x) {
      return uni ? std::max(x.get(f), 0.0) : x.get(f);
    };
    targets.push_back(std::move(t));
  }
}

void add_lip_corner_correctives(Context& ctx, std::vector<Target>& targets) {
  const deform::ControlPointDesign& design = ctx.driver().deformer().design();
  auto find = [&](int fap) -> Target* {
    for (Target& t : targets)
      if (t.fap == fap) return &t;
    return nullptr;
  };
  std::vector<Target> out;
  for (const auto& [outer, inner] : {std::pair{"8.3", "2.4"}, std::pair{"8.4", "2.5"}}) {
    const int o = design.find(outer), i = design.find(inner);
    if (o < 0 || i < 0) continue;
    const deform::ControlPoint& po = design.points[static_cast<size_t>(o)];
    const deform::ControlPoint& pi = design.points[static_cast<size_t>(i)];
    if (po.role != deform::CpRole::kActive || pi.role != deform::CpRole::kActive) continue;
    // A lower-mouth corner rides the jaw (its shift moves it sideways) before the rule.
    if (po.region == face::Region::kLowerMouth || pi.region == face::Region::kLowerMouth) continue;
    const double side = po.position[0] >= pi.position[0] ? 1.0 : -1.0;
    const double gap = side * (po.position[0] - pi.position[0]);
    if (!(gap > 0)) continue;
    const auto of = point_faps(ctx, targets, static_cast<size_t>(o), 0, side);
    const auto inf = point_faps(ctx, targets, static_cast<size_t>(i), 0, side);
    if (of.empty() || inf.empty()) continue;
    // What the rule did in each FAP's probe, per FAP unit (a FAP of one corner moves only
    // the other): (fap, outer push, inner push).
    std::vector<std::tuple<int, double, double>> baked;
    for (const auto& [f, a] : of) {
      const double p = ctx.probe(f);
      baked.emplace_back(f, 0.0, corner_push(a * p, 0, gap).second / p);
    }
    for (const auto& [f, a] : inf) {
      const double p = ctx.probe(f);
      baked.emplace_back(f, corner_push(0, a * p, gap).first / p, 0.0);
    }
    // Each corner's response to one model unit of its own outward displacement: from a FAP
    // whose probe the rule left alone, or the other corner's taken out of one it pushed.
    Eigen::VectorXf so, sno, si, sni;
    for (const auto& [f, po_, pi_] : baked) {
      const bool is_outer =
          std::any_of(of.begin(), of.end(), [&](auto& x) { return x.first == f; });
      const double a =
          is_outer
              ? std::find_if(of.begin(), of.end(), [&](auto& x) { return x.first == f; })->second
              : std::find_if(inf.begin(), inf.end(), [&](auto& x) { return x.first == f; })->second;
      if (po_ != 0 || pi_ != 0) continue;
      const Target* t = fap_target(targets, f);
      if (is_outer && so.size() == 0) {
        so = t->shape / static_cast<float>(a);
        sno = t->nshape / static_cast<float>(a);
      }
      if (!is_outer && si.size() == 0) {
        si = t->shape / static_cast<float>(a);
        sni = t->nshape / static_cast<float>(a);
      }
    }
    if (si.size() == 0 && so.size() > 0) {
      for (const auto& [f, a] : inf) {
        const Target* t = fap_target(targets, f);
        const double po_ = std::get<1>(*std::find_if(baked.begin(), baked.end(),
                                                     [&](auto& x) { return std::get<0>(x) == f; }));
        si = (t->shape - static_cast<float>(po_) * so) / static_cast<float>(a);
        sni = (t->nshape - static_cast<float>(po_) * sno) / static_cast<float>(a);
        break;
      }
    }
    if (so.size() == 0 && si.size() > 0) {
      for (const auto& [f, a] : of) {
        const Target* t = fap_target(targets, f);
        const double pi_ = std::get<2>(*std::find_if(baked.begin(), baked.end(),
                                                     [&](auto& x) { return std::get<0>(x) == f; }));
        so = (t->shape + static_cast<float>(pi_) * si) / static_cast<float>(a);
        sno = (t->nshape + static_cast<float>(pi_) * sni) / static_cast<float>(a);
        break;
      }
    }
    if (so.size() == 0 || si.size() == 0) continue;
    // The FAP targets become the DFFD's linear response alone; the rule is the correctives'.
    for (const auto& [f, po_, pi_] : baked) {
      Target* t = find(f);
      t->shape -= static_cast<float>(po_) * so - static_cast<float>(pi_) * si;
      t->nshape -= static_cast<float>(po_) * sno - static_cast<float>(pi_) * sni;
    }
    // Weights in units of the first outer FAP's displacement.
    const double u = std::fabs(of[0].second);
    json ofaps = json::array(), ocs = json::array(), ifaps = json::array(), ics = json::array();
    std::string osum, isum;
    auto term = [](int f, double c) {
      const std::string v =
          fapu::fap(f).unidirectional ? "max(" + fap_name(f) + ", 0)" : fap_name(f);
      return num(c) + " * " + v;
    };
    std::vector<std::pair<int, double>> oc, ic;
    for (const auto& [f, a] : of) {
      oc.emplace_back(f, a / u);
      ofaps.push_back(f);
      ocs.push_back(a / u);
      osum += (osum.empty() ? "" : " + ") + term(f, a / u);
    }
    for (const auto& [f, a] : inf) {
      ic.emplace_back(f, a / u);
      ifaps.push_back(f);
      ics.push_back(a / u);
      isum += (isum.empty() ? "" : " + ") + term(f, a / u);
    }
    const double g = gap / u;
    json faps = ofaps;
    for (const auto& f : ifaps) faps.push_back(f);
    for (const bool moves_outer : {true, false}) {
      Target t;
      t.shape = static_cast<float>(moves_outer ? u : -u) * (moves_outer ? so : si);
      t.nshape = static_cast<float>(moves_outer ? u : -u) * (moves_outer ? sno : sni);
      t.name = std::string("lip_corner_") + (moves_outer ? outer : inner) + "_push";
      const std::string share = moves_outer ? "max(I, 0)" : "max(-O, 0)";
      t.doc = {{"kind", "lip_corner_push"},
               {"moves", moves_outer ? "outer" : "inner"},
               {"points", {outer, inner}},
               {"faps", faps},
               {"outer_faps", ofaps},
               {"outer_coefficients", ocs},
               {"inner_faps", ifaps},
               {"inner_coefficients", ics},
               {"gap", g},
               {"formula", "O = " + osum + "; I = " + isum + "; d = I - O - " + num(g / 2) +
                               "; h = " + num(g / 4) +
                               "; push = d <= -h ? 0 : d >= h ? d : (d + h)^2 / (4 h); weight = "
                               "push * " +
                               share + " / (max(-O, 0) + max(I, 0)), 0 when that is 0"}};
      t.weight = [oc, ic, g, moves_outer](const drive::FapValues& x) {
        double ov = 0, iv = 0;
        for (const auto& [f, c] : oc) ov += c * fap_value(x, f);
        for (const auto& [f, c] : ic) iv += c * fap_value(x, f);
        const auto p = corner_push(ov, iv, g);
        return moves_outer ? p.first : p.second;
      };
      out.push_back(std::move(t));
    }
  }
  for (Target& t : out) targets.push_back(std::move(t));
}

void add_jaw_lip_correctives(Context& ctx, std::vector<Target>& targets) {
  constexpr int kOpenJaw = 3;
  const Target* jaw = fap_target(targets, kOpenJaw);
  if (!jaw) return;
  const Eigen::VectorXf jaw_shape = jaw->shape;  // `targets` grows below
  const drive::MotionMapper& mapper = ctx.driver().mapper();
  const deform::ControlPointDesign& design = ctx.driver().deformer().design();
  std::vector<Target> out;
  for (size_t c = 0; c < design.points.size(); ++c) {
    const deform::ControlPoint& cp = design.points[c];
    // The deformer's jaw-hybrid points: every active point of the lower mouth.
    if (cp.role != deform::CpRole::kActive || cp.region != face::Region::kLowerMouth) continue;
    const int64_t mi = ctx.morph_index(cp.vertex);
    if (mi < 0) continue;  // indirect, or not on the morphing mesh
    // The FAPs that move p along y, with their displacement per FAP unit.
    std::vector<std::pair<int, double>> lips;
    for (int f = 3; f <= fapu::kNumFaps; ++f) {
      const drive::Route& r = mapper.routing()[static_cast<size_t>(f - 1)];
      if (!mapper.routable(f) || r.target != drive::Target::kPoint || r.feature_point < 0 ||
          mapper.control_of(r.feature_point) != static_cast<int32_t>(c))
        continue;
      const double dy = drive::physical_amount(r, 1.0, mapper.fapus()) * r.axis[1];
      if (std::fabs(dy) > 0 && fap_target(targets, f)) lips.emplace_back(f, dy);
    }
    if (lips.empty()) continue;
    const double a0 = std::fabs(lips[0].second);
    // The rig's jaw lowers p by `descent` per open_jaw unit.
    const double descent = -jaw_shape[static_cast<Eigen::Index>(3 * mi + 1)];
    if (!(descent * ctx.probe(kOpenJaw) > ctx.still())) continue;
    const double k = descent / a0;
    std::vector<std::pair<int, double>> coef;  // (fap, c_i)
    std::vector<bool> uni;
    json faps = json::array(), cs = json::array();
    std::string sum;
    for (const auto& [f, dy] : lips) {
      coef.emplace_back(f, dy / a0);
      uni.push_back(fapu::fap(f).unidirectional);
      faps.push_back(f);
      cs.push_back(dy / a0);
      const std::string term = uni.back() ? "max(" + fap_name(f) + ", 0)" : fap_name(f);
      sum += (sum.empty() ? "" : " + ") + num(dy / a0) + " * " + term;
    }
    faps.push_back(kOpenJaw);
    Target t;
    // p's lift by |dy per unit of fap_0|: fap_0's own target, its sign turned to a lift.
    const Target* lip = fap_target(targets, lips[0].first);
    const float sign = lips[0].second > 0 ? 1.0f : -1.0f;
    t.shape = sign * lip->shape;
    t.nshape = sign * lip->nshape;
    t.name = "open_jaw_x_" + fap_name(lips[0].first);
    if (lips.size() > 1) t.name += "_" + std::string(cp.name);
    t.doc = {{"kind", "jaw_lip_share"},
             {"point", cp.name},
             {"faps", faps},
             {"coefficients", cs},
             {"jaw_coefficient", k},
             {"formula", "min(max(-(" + sum + "), 0), " + num(k) + " * max(open_jaw, 0))"}};
    t.weight = [coef, uni, k](const drive::FapValues& x) {
      double u = 0;
      for (size_t i = 0; i < coef.size(); ++i) {
        const double v = x.get(coef[i].first);
        u += coef[i].second * (uni[i] ? std::max(v, 0.0) : v);
      }
      return std::min(std::max(-u, 0.0), k * std::max(x.get(kOpenJaw), 0.0));
    };
    out.push_back(std::move(t));
  }
  for (Target& t : out) targets.push_back(std::move(t));
}

void add_corrective_targets(Context& ctx, std::vector<Target>& targets) {
  const deform::Deformer& def = ctx.driver().deformer();
  const size_t ns = def.corrective_shape_count();
  if (ns == 0) return;
  const std::span<const deform::CorrectiveChannel> channels = def.corrective_channels();
  // Each FAP's channels, with the sign of its input for a positive FAP value: the FAP alone
  // at +-its standard range through the driver's own mapping.
  drive::MotionMapper mapper = ctx.driver().mapper();  // map() keeps what it saw
  std::vector<double> d(3 * def.control_point_count());
  deform::RigidMotion rigid;
  struct Mover {
    int fap;
    double up, down;  // the input at +range and at -range (0 for a unidirectional FAP)
  };
  std::vector<std::vector<Mover>> movers(channels.size());
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    if (!mapper.routable(f)) continue;
    std::vector<double> up(channels.size()), down(channels.size());
    for (int k = 0; k < 2; ++k) {
      drive::FapValues v;
      v.at(f) = (k == 0 ? 1 : -1) * drive::standard_range(f);
      mapper.map(v, d, rigid);
      for (size_t c = 0; c < channels.size(); ++c)
        (k == 0 ? up : down)[c] = deform::corrective_input(channels[c], d, rigid);
    }
    for (size_t c = 0; c < channels.size(); ++c)
      if (up[c] != 0 || down[c] != 0) movers[c].push_back({f, up[c], down[c]});
  }
  for (size_t i = 0; i < ns; ++i) {
    const deform::CorrectiveShape cs = def.corrective_shape(i);
    const deform::CorrectiveChannel& ch = channels[cs.channel];
    const double limit = cs.negative ? ch.negative : ch.positive;
    // The FAPs that take the input towards this limit, and with which sign of their value.
    json faps = json::array();
    std::string name;
    for (const Mover& mv : movers[cs.channel]) {
      const bool by_up = mv.up * limit > 0, by_down = mv.down * limit > 0;
      if (!by_up && !by_down) continue;
      faps.push_back(mv.fap);
      if (name.empty()) name = "corrective:" + fap_name(mv.fap) + (by_up ? ":+" : ":-");
    }
    if (name.empty())  // no FAP reaches it (a custom routing): the channel's index
      name = "corrective:channel_" + std::to_string(cs.channel) + (cs.negative ? ":-" : ":+");
    Target t;
    t.name = name;
    t.shape = ctx.corrective_shape(i);
    t.nshape = ctx.corrective_nshape(i);
    t.corrective = static_cast<int>(i);
    t.doc = {{"kind", "corrective"},
             {"faps", faps},
             {"limit", limit},
             {"formula",
              "the player's weight of this corrective shape in the frame (docs/method.md "
              "\"Corrective shapes\": the input over its limit, gated by how far the frame "
              "squeezes the shape's triangles, shared among the shapes on the same regions, "
              "to the shape's power, 0 below 1/1000); it reads the pose, not the FAP values "
              "alone, so only the weights animation holds it"}};
    targets.push_back(std::move(t));
  }
}

}  // namespace m4face::interop::rig
