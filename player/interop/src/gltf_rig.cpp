// The per-FAP glTF rig's targets and weight functions (see gltf_rig.h).
#include "gltf_rig.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "m4face/deform/control_points.h"
#include "m4face/drive/routing.h"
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

}  // namespace m4face::interop::rig
