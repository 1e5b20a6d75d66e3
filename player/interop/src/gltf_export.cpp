// glTF 2.0 binary export of an animated face (see gltf_export.h).
#include "m4face/interop/gltf_export.h"

#include <png.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>

#include "gltf_rig.h"
#include "m4face/drive/timing.h"

namespace m4face::interop {
namespace {

using nlohmann::json;
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kFloat = 5126, kUint = 5125, kUshort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// The binary chunk and the JSON arrays that index into it.
class GlbBuilder {
 public:
  int view(const void* data, size_t bytes, int target) {
    while (bin_.size() % 4) bin_.push_back(0);
    const size_t offset = bin_.size();
    const auto* p = static_cast<const uint8_t*>(data);
    bin_.insert(bin_.end(), p, p + bytes);
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}};
    if (target > 0) v["target"] = target;
    views_.push_back(v);
    return static_cast<int>(views_.size()) - 1;
  }
  // A float accessor of `count` elements of `comps` components, with min/max.
  int floats(const std::vector<float>& data, int comps, const char* type, int target, bool bounds) {
    const int v = view(data.data(), data.size() * sizeof(float), target);
    json a = {{"bufferView", v},
              {"componentType", kFloat},
              {"count", data.size() / static_cast<size_t>(comps)},
              {"type", type}};
    if (bounds) {
      std::vector<float> lo(static_cast<size_t>(comps), std::numeric_limits<float>::infinity());
      std::vector<float> hi(static_cast<size_t>(comps), -std::numeric_limits<float>::infinity());
      for (size_t i = 0; i < data.size(); ++i) {
        const size_t c = i % static_cast<size_t>(comps);
        lo[c] = std::min(lo[c], data[i]);
        hi[c] = std::max(hi[c], data[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors_.push_back(a);
    return static_cast<int>(accessors_.size()) - 1;
  }
  // The same as floats() (min/max when `bounds`), stored sparse when that is smaller: an
  // accessor of zeros (no bufferView) with the non-zero elements substituted (glTF 2.0
  // §3.6.2.4), or no substitution at all when every element is zero. Morph targets that
  // move a small part of a mesh (each corrective shape, most FAP targets) take a fraction
  // of their dense size.
  int sparse_floats(const std::vector<float>& data, int comps, const char* type, bool bounds) {
    const auto n = static_cast<size_t>(comps);
    std::vector<uint32_t> at;
    std::vector<float> values;
    for (size_t e = 0; e * n < data.size(); ++e) {
      bool zero = true;
      for (size_t c = 0; c < n; ++c) zero = zero && data[e * n + c] == 0.0f;
      if (zero) continue;
      at.push_back(static_cast<uint32_t>(e));
      values.insert(values.end(), data.begin() + static_cast<long>(e * n),
                    data.begin() + static_cast<long>((e + 1) * n));
    }
    // Dense: 4 n bytes per element; sparse: 4 (index) + 4 n per non-zero one.
    if (at.size() * (4 + 4 * n) >= data.size() * 4)
      return floats(data, comps, type, kArrayBuffer, bounds);
    json a = {{"componentType", kFloat}, {"count", data.size() / n}, {"type", type}};
    if (!at.empty()) {
      const int iv = view(at.data(), at.size() * 4, -1);
      const int vv = view(values.data(), values.size() * 4, -1);
      a["sparse"] = {{"count", at.size()},
                     {"indices", {{"bufferView", iv}, {"componentType", kUint}}},
                     {"values", {{"bufferView", vv}}}};
    }
    if (bounds) {
      std::vector<float> lo(n, std::numeric_limits<float>::infinity());
      std::vector<float> hi(n, -std::numeric_limits<float>::infinity());
      for (size_t i = 0; i < data.size(); ++i) {
        lo[i % n] = std::min(lo[i % n], data[i]);
        hi[i % n] = std::max(hi[i % n], data[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors_.push_back(a);
    return static_cast<int>(accessors_.size()) - 1;
  }
  int indices(const std::vector<uint32_t>& idx, uint32_t vertex_count) {
    int v;
    int type;
    if (vertex_count <= 65535) {
      std::vector<uint16_t> s(idx.begin(), idx.end());
      v = view(s.data(), s.size() * 2, kElementArrayBuffer);
      type = kUshort;
    } else {
      v = view(idx.data(), idx.size() * 4, kElementArrayBuffer);
      type = kUint;
    }
    accessors_.push_back(
        {{"bufferView", v}, {"componentType", type}, {"count", idx.size()}, {"type", "SCALAR"}});
    return static_cast<int>(accessors_.size()) - 1;
  }
  std::vector<uint8_t>& bin() { return bin_; }
  json& views() { return views_; }
  json& accessors() { return accessors_; }

 private:
  std::vector<uint8_t> bin_;
  json views_ = json::array();
  json accessors_ = json::array();
};

void png_write_vec(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void png_flush_none(png_structp) {}

Result<std::vector<uint8_t>> encode_png(const face::Texture& t) {
  std::vector<uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return make_error(ErrorKind::kIo, "libpng: cannot create the writer");
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return make_error(ErrorKind::kIo, "libpng: cannot encode a texture");
  }
  png_set_write_fn(png, &out, png_write_vec, png_flush_none);
  png_set_IHDR(png, info, static_cast<png_uint_32>(t.width), static_cast<png_uint_32>(t.height), 8,
               PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < t.height; ++y)
    png_write_row(png, const_cast<png_bytep>(&t.rgba[static_cast<size_t>(y) * t.width * 4]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

struct RigidFit {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// The rotation and translation taking `x` (n by 3) closest to `y`, and the largest
// distance left.
RigidFit kabsch(const float* x, const float* y, size_t n, double* worst) {
  Eigen::Vector3d cx = Eigen::Vector3d::Zero(), cy = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    cx += Eigen::Vector3d(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    cy += Eigen::Vector3d(y[3 * i], y[3 * i + 1], y[3 * i + 2]);
  }
  cx /= static_cast<double>(n);
  cy /= static_cast<double>(n);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i)
    h += (Eigen::Vector3d(x[3 * i], x[3 * i + 1], x[3 * i + 2]) - cx) *
         (Eigen::Vector3d(y[3 * i], y[3 * i + 1], y[3 * i + 2]) - cy).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d(2, 2) = -1;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  RigidFit f;
  f.q = Eigen::Quaterniond(r).normalized();
  f.t = cy - r * cx;
  double w = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = r * Eigen::Vector3d(x[3 * i], x[3 * i + 1], x[3 * i + 2]) + f.t;
    w = std::max(w, (p - Eigen::Vector3d(y[3 * i], y[3 * i + 1], y[3 * i + 2])).norm());
  }
  *worst = w;
  return f;
}

Error io_error(const std::string& path, const std::string& what) {
  Location w;
  w.file = path;
  return make_error(ErrorKind::kIo, what, w);
}

Status write_file(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return io_error(path, "cannot create " + tmp);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return io_error(path, "write error");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return io_error(path, "cannot rename the temporary file: " + ec.message());
  }
  return {};
}

void append_u32(std::vector<uint8_t>& v, uint32_t x) {
  for (int i = 0; i < 4; ++i) v.push_back(static_cast<uint8_t>(x >> (8 * i)));
}

}  // namespace

Status export_gltf(drive::Driver& driver, codec::FapStream& stream, const GltfSettings& s,
                   const std::string& path, GltfReport* report) {
  const face::FaceModel& face = driver.face();
  const size_t n = face.vertex_count();
  if (!(s.max_error_mm > 0) || s.max_targets < 1)
    return make_error(ErrorKind::kUsage, "the error bound and the target limit must be positive");
  const double scale_mm = face.unit_mm > 0 ? face.unit_mm : 1;
  const double bound = s.max_error_mm / scale_mm;  // model units

  // ---- The head's pivot, as the deformation engine takes it. ----
  bool head_node = false;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  if (const face::FeaturePoint* p = face.feature_point("7.1"); p && p->present) {
    pivot = {p->position.x, p->position.y, p->position.z};
    head_node = true;
  } else if (const face::FeaturePoint* a = face.feature_point("2.13"),
             *b = face.feature_point("2.14");
             a && b && a->present && b->present) {
    pivot = 0.5 * Eigen::Vector3d(a->position.x + b->position.x, a->position.y + b->position.y,
                                  a->position.z + b->position.z);
    head_node = true;
  }

  // ---- Drive every frame; keep positions and normals in the head's frame. ----
  std::vector<double> times;
  std::vector<Eigen::Quaterniond> head_q;
  std::vector<float> qpos, qnrm;
  std::vector<drive::FapValues> values;
  // The per-FAP rig: the player's weight of each corrective shape per frame (its
  // corrective targets' weights, rig::add_corrective_targets), ncs per frame.
  const size_t ncs = s.per_fap_targets ? driver.deformer().corrective_shape_count() : 0;
  std::vector<double> corrective_w;
  std::vector<float> pos(n * 3), nrm(n * 3);
  double duration = 0;
  int64_t dropped = 0;
  auto keep = [&](double t, const drive::FapValues& v) -> Status {
    if (!times.empty() && t <= times.back()) {
      ++dropped;
      return {};
    }
    if (static_cast<int64_t>((times.size() + 1) * n * 6) > s.max_floats)
      return make_error(ErrorKind::kLimitExceeded,
                        "the animation is too long to export at once (" +
                            std::to_string(times.size()) + " frames of " + std::to_string(n) +
                            " vertices); resample it with a lower --fps");
    const deform::RigidMotion& m = driver.rigid();
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    if (head_node)
      r = (Eigen::AngleAxisd(m.head_yaw, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(m.head_pitch, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(m.head_roll, Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
    Eigen::Quaterniond q(r);
    if (!head_q.empty() && q.dot(head_q.back()) < 0) q.coeffs() = -q.coeffs();
    head_q.push_back(q);
    times.push_back(t);
    values.push_back(v);
    if (ncs > 0) {
      const std::span<const double> cw = driver.deformer().corrective_weights();
      corrective_w.insert(corrective_w.end(), cw.begin(), cw.begin() + static_cast<long>(ncs));
    }
    const Eigen::Matrix3d rt = r.transpose();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p =
          rt * (Eigen::Vector3d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]) - pivot) + pivot;
      const Eigen::Vector3d nn = rt * Eigen::Vector3d(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
      for (int c = 0; c < 3; ++c) {
        qpos.push_back(static_cast<float>(p[c]));
        qnrm.push_back(static_cast<float>(nn[c]));
      }
    }
    return {};
  };
  if (s.fps > 0) {
    drive::SamplerSettings ss;
    ss.resolve = s.resolve;
    drive::FapSampler sampler(stream, ss);
    drive::FapValues v;
    for (int64_t k = 0;; ++k) {
      const double t = static_cast<double>(k) / s.fps;
      auto more = sampler.sample(t, v);
      if (!more.ok()) return more.error();
      if (!*more) break;
      driver.apply(v, pos, nrm);
      if (Status st = keep(t, v); !st.ok()) return st;
    }
    duration = sampler.end_time();
  } else {
    drive::FrameClock clock(stream.info().fps);
    codec::FapFrame frame;
    double last = 0;
    for (;;) {
      auto more = stream.next(frame);
      if (!more.ok()) return more.error();
      if (!*more) break;
      last = clock.time_of(frame);
      driver.apply(frame, pos, nrm);
      if (Status st = keep(last, driver.resolved()); !st.ok()) return st;
    }
    duration = last + 1 / clock.fps();
  }
  const size_t nf = times.size();
  if (nf == 0) return make_error(ErrorKind::kInvalid, "the stream holds no frame");
  if (!(duration > times.back())) duration = times.back() + 1e-3;

  // ---- Rigid parts: eyeballs and teeth (and, per FAP, the eyeballs only). ----
  const size_t np = face.parts.size();
  enum class Role { kMorph, kRigid, kStatic };
  std::vector<Role> role(np, Role::kMorph);
  std::vector<std::vector<RigidFit>> fits(np);
  double worst_rigid = 0;
  for (size_t p = 0; p < np; ++p) {
    const face::Part& part = face.parts[p];
    const bool candidate =
        part.kind == face::PartKind::kEyeLeft || part.kind == face::PartKind::kEyeRight ||
        (!s.per_fap_targets &&
         (part.kind == face::PartKind::kTeethUpper || part.kind == face::PartKind::kTeethLower));
    if (!candidate || part.vertex_count < 3) continue;
    double worst = 0;
    fits[p].reserve(nf);
    for (size_t k = 0; k < nf; ++k) {
      double w;
      fits[p].push_back(kabsch(&face.positions[3 * part.first_vertex],
                               &qpos[(k * n + part.first_vertex) * 3], part.vertex_count, &w));
      worst = std::max(worst, w);
    }
    if (worst <= 0.25 * bound) {
      role[p] = Role::kRigid;
      worst_rigid = std::max(worst_rigid, worst);
    } else {
      fits[p].clear();
    }
  }

  // ---- The morph basis. ----
  std::vector<uint32_t> morph_vertices;  // global indices, by part
  std::vector<size_t> part_morph_offset(np, 0);
  for (size_t p = 0; p < np; ++p) {
    if (role[p] != Role::kMorph) continue;
    part_morph_offset[p] = morph_vertices.size();
    for (uint32_t v = 0; v < face.parts[p].vertex_count; ++v)
      morph_vertices.push_back(face.parts[p].first_vertex + v);
  }
  const size_t m = morph_vertices.size();
  RowMat d(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(3 * m));
  RowMat dn(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(3 * m));
  for (size_t k = 0; k < nf; ++k)
    for (size_t j = 0; j < m; ++j)
      for (int c = 0; c < 3; ++c) {
        const size_t g = morph_vertices[j] * 3 + static_cast<size_t>(c);
        d(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(3 * j + static_cast<size_t>(c))) =
            qpos[k * n * 3 + g] - face.positions[g];
        dn(static_cast<Eigen::Index>(k),
           static_cast<Eigen::Index>(3 * j + static_cast<size_t>(c))) =
            qnrm[k * n * 3 + g] - face.normals[g];
      }
  // A part whose vertices never move is static.
  {
    const double still = 1e-6 * bound;
    for (size_t p = 0; p < np; ++p) {
      if (role[p] != Role::kMorph) continue;
      const auto c0 = static_cast<Eigen::Index>(3 * part_morph_offset[p]);
      const auto cw = static_cast<Eigen::Index>(3 * face.parts[p].vertex_count);
      if (cw == 0 || d.middleCols(c0, cw).cwiseAbs().maxCoeff() <= still) role[p] = Role::kStatic;
    }
  }
  qpos.clear();
  qpos.shrink_to_fit();
  qnrm.clear();
  qnrm.shrink_to_fit();

  RowMat basis;   // K by 3m position targets
  RowMat nbasis;  // K by 3m normal targets
  RowMat w;       // nf by K weights
  std::vector<std::string> target_names;
  json target_weights = json::array();  // per-FAP rig: each target's weight function
  auto vertex_error = [&](const RowMat& e, double* mx, double* rms) {
    double worst = 0, sum = 0;
    for (Eigen::Index k = 0; k < e.rows(); ++k)
      for (Eigen::Index j = 0; j + 2 < e.cols(); j += 3) {
        const double x = e(k, j), y = e(k, j + 1), z = e(k, j + 2);
        const double d2 = x * x + y * y + z * z;
        worst = std::max(worst, d2);
        sum += d2;
      }
    *mx = std::sqrt(worst);
    *rms = e.size() ? std::sqrt(sum / (static_cast<double>(e.size()) / 3)) : 0;
  };
  double max_err = 0, rms_err = 0;
  if (m > 0 && s.per_fap_targets) {
    // The per-FAP rig (gltf_rig.h): one linear target per FAP, then the correctives, each
    // target's weight a documented function of the frame's FAP values, and the player's
    // corrective shapes, weighted as the player weighed them in each frame.
    rig::Context ctx(driver, morph_vertices, s.probe_units, s.probe_au, 1e-6 * bound);
    std::vector<rig::Target> targets;
    rig::add_fap_targets(ctx, targets);
    rig::add_lip_corner_correctives(ctx, targets);
    rig::add_jaw_lip_correctives(ctx, targets);
    rig::add_corrective_targets(ctx, targets);
    const auto k = static_cast<Eigen::Index>(targets.size());
    basis.resize(k, static_cast<Eigen::Index>(3 * m));
    nbasis.resize(k, static_cast<Eigen::Index>(3 * m));
    w.resize(static_cast<Eigen::Index>(nf), k);
    for (Eigen::Index i = 0; i < k; ++i) {
      const rig::Target& t = targets[static_cast<size_t>(i)];
      basis.row(i) = t.shape;
      nbasis.row(i) = t.nshape;
      for (size_t f = 0; f < nf; ++f)
        w(static_cast<Eigen::Index>(f), i) = static_cast<float>(
            t.corrective >= 0 ? corrective_w[f * ncs + static_cast<size_t>(t.corrective)]
                              : t.weight(values[f]));
      target_names.push_back(t.name);
      target_weights.push_back(t.doc);
    }
    const RowMat e = d - w * basis;
    vertex_error(e, &max_err, &rms_err);
  } else if (m > 0) {
    // Truncated (uncentred) principal components: eigenvectors of the frames' Gram matrix
    // on at most 1500 evenly spaced frames, then every frame projected on them.
    const size_t sub = std::min<size_t>(nf, 1500);
    RowMat ds(static_cast<Eigen::Index>(sub), d.cols());
    for (size_t i = 0; i < sub; ++i)
      ds.row(static_cast<Eigen::Index>(i)) = d.row(static_cast<Eigen::Index>(i * nf / sub));
    const Eigen::MatrixXd g = (ds * ds.transpose()).cast<double>();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(g);
    const Eigen::VectorXd ev = eig.eigenvalues();
    const Eigen::MatrixXd u = eig.eigenvectors();
    RowMat e = d;
    std::vector<Eigen::VectorXf> comps;
    double cur_max = 0, cur_rms = 0;
    vertex_error(e, &cur_max, &cur_rms);
    const double top = ev.size() ? ev[ev.size() - 1] : 0;
    for (Eigen::Index i = ev.size() - 1; i >= 0 && cur_max > bound; --i) {
      if (static_cast<int>(comps.size()) >= s.max_targets) break;
      if (!(ev[i] > 1e-12 * top) || ev[i] <= 0) break;
      Eigen::VectorXf v =
          (ds.transpose() * u.col(i).cast<float>()) / static_cast<float>(std::sqrt(ev[i]));
      // Re-orthogonalise against the kept components (float round-off).
      for (const auto& c : comps) v -= c * c.dot(v);
      const float len = v.norm();
      if (!(len > 1e-6f)) continue;
      v /= len;
      const Eigen::VectorXf a = e * v;  // this component's weights
      e.noalias() -= a * v.transpose();
      comps.push_back(v);
      vertex_error(e, &cur_max, &cur_rms);
    }
    if (cur_max > bound)
      return make_error(ErrorKind::kLimitExceeded,
                        "the morph basis needs more than " + std::to_string(comps.size()) +
                            " targets to keep every vertex within " +
                            std::to_string(s.max_error_mm) + " mm (reached " +
                            std::to_string(cur_max * scale_mm) +
                            " mm): raise --gltf-max-targets or --gltf-max-error");
    const auto k = static_cast<Eigen::Index>(comps.size());
    basis.resize(k, d.cols());
    for (Eigen::Index i = 0; i < k; ++i) basis.row(i) = comps[static_cast<size_t>(i)].transpose();
    w = d * basis.transpose();
    // Normal targets: least squares for the same weights.
    if (k > 0) {
      const Eigen::MatrixXf wtw = w.transpose() * w;
      nbasis = wtw.ldlt().solve(w.transpose() * dn);
    }
    // Scale each target to its largest use, so the weights run within -1..1 (what
    // sliders in Blender and most engines expect) and a target is a real extreme pose.
    for (Eigen::Index i = 0; i < k; ++i) {
      const float top_w = w.col(i).cwiseAbs().maxCoeff();
      if (!(top_w > 0)) continue;
      basis.row(i) *= top_w;
      nbasis.row(i) *= top_w;
      w.col(i) /= top_w;
    }
    max_err = cur_max;
    rms_err = cur_rms;
    for (Eigen::Index i = 0; i < k; ++i) target_names.push_back("component_" + std::to_string(i));
  }
  max_err = std::max(max_err, worst_rigid);
  const auto nk = static_cast<int>(basis.rows());

  // ---- The file. ----
  GlbBuilder b;
  json images = json::array(), textures = json::array(), materials = json::array(),
       meshes = json::array(), nodes = json::array();
  std::vector<int> texture_of(face.textures.size(), -1);
  for (size_t p = 0; p < np; ++p) {
    const face::Part& part = face.parts[p];
    json mat = {
        {"name", part.name},
        {"pbrMetallicRoughness",
         {{"baseColorFactor", part.color}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}}};
    if (part.color[3] < 1) mat["alphaMode"] = "BLEND";
    if (part.texture >= 0 && static_cast<size_t>(part.texture) < face.textures.size()) {
      int& t = texture_of[static_cast<size_t>(part.texture)];
      if (t < 0) {
        auto png = encode_png(face.textures[static_cast<size_t>(part.texture)]);
        if (!png.ok()) return png.error();
        const int v = b.view(png->data(), png->size(), -1);
        images.push_back({{"bufferView", v}, {"mimeType", "image/png"}});
        textures.push_back({{"source", images.size() - 1}, {"sampler", 0}});
        t = static_cast<int>(textures.size()) - 1;
      }
      mat["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", t}};
    }
    materials.push_back(mat);
  }
  // One primitive per part: its own vertex arrays.
  auto primitive = [&](size_t p) {
    const face::Part& part = face.parts[p];
    const uint32_t a = part.first_vertex, c = part.vertex_count;
    std::vector<float> vp(face.positions.begin() + 3 * a, face.positions.begin() + 3 * (a + c));
    std::vector<float> vn(c * 3);
    for (uint32_t i = 0; i < c; ++i) {
      Eigen::Vector3f x(face.normals[3 * (a + i)], face.normals[3 * (a + i) + 1],
                        face.normals[3 * (a + i) + 2]);
      if (!(x.norm() > 1e-12f)) x = Eigen::Vector3f::UnitZ();
      x.normalize();
      for (int k = 0; k < 3; ++k) vn[3 * i + static_cast<uint32_t>(k)] = x[k];
    }
    json attr = {{"POSITION", b.floats(vp, 3, "VEC3", kArrayBuffer, true)},
                 {"NORMAL", b.floats(vn, 3, "VEC3", kArrayBuffer, false)}};
    if (face.uvs.size() == face.vertex_count() * 2) {
      std::vector<float> uv(c * 2);
      bool any = part.texture >= 0;
      for (uint32_t i = 0; i < c; ++i) {
        uv[2 * i] = face.uvs[2 * (a + i)];
        uv[2 * i + 1] = 1.0f - face.uvs[2 * (a + i) + 1];
        any = any || face.uvs[2 * (a + i)] != 0 || face.uvs[2 * (a + i) + 1] != 0;
      }
      if (any) attr["TEXCOORD_0"] = b.floats(uv, 2, "VEC2", kArrayBuffer, false);
    }
    if (face.colors.size() == face.vertex_count() * 4) {
      std::vector<float> col(face.colors.begin() + 4 * a, face.colors.begin() + 4 * (a + c));
      bool white = true;
      for (float x : col) white = white && x == 1.0f;
      if (!white) {
        for (float& x : col) x = std::clamp(x, 0.0f, 1.0f);
        attr["COLOR_0"] = b.floats(col, 4, "VEC4", kArrayBuffer, false);
      }
    }
    std::vector<uint32_t> idx;
    idx.reserve(part.triangle_count * 3);
    for (uint32_t t = part.first_triangle; t < part.first_triangle + part.triangle_count; ++t)
      for (int k = 0; k < 3; ++k)
        idx.push_back(face.triangles[3 * t + static_cast<uint32_t>(k)] - a);
    json prim = {{"attributes", attr}, {"material", p}, {"mode", 4}};
    if (!idx.empty()) prim["indices"] = b.indices(idx, c);
    if (role[p] == Role::kMorph && nk > 0) {
      json targets = json::array();
      const size_t off = part_morph_offset[p];
      for (int k = 0; k < nk; ++k) {
        std::vector<float> tp(c * 3), tn(c * 3);
        for (size_t i = 0; i < c * 3; ++i) {
          tp[i] = basis(k, static_cast<Eigen::Index>(3 * off + i));
          tn[i] = nbasis(k, static_cast<Eigen::Index>(3 * off + i));
        }
        targets.push_back({{"POSITION", b.sparse_floats(tp, 3, "VEC3", true)},
                           {"NORMAL", b.sparse_floats(tn, 3, "VEC3", false)}});
      }
      prim["targets"] = targets;
    }
    return prim;
  };

  GltfReport rep;
  json head_children = json::array();
  json morph_prims = json::array(), static_prims = json::array();
  std::vector<std::pair<size_t, int>> rigid_nodes;  // part, node
  for (size_t p = 0; p < np; ++p) {
    if (face.parts[p].vertex_count == 0 || face.parts[p].triangle_count == 0) continue;
    if (role[p] == Role::kMorph) {
      morph_prims.push_back(primitive(p));
      rep.morph_parts.push_back(face.parts[p].name);
    } else if (role[p] == Role::kStatic) {
      static_prims.push_back(primitive(p));
      rep.static_parts.push_back(face.parts[p].name);
    } else {
      meshes.push_back({{"name", face.parts[p].name}, {"primitives", json::array({primitive(p)})}});
      nodes.push_back({{"name", face.parts[p].name}, {"mesh", meshes.size() - 1}});
      rigid_nodes.emplace_back(p, static_cast<int>(nodes.size()) - 1);
      head_children.push_back(nodes.size() - 1);
      rep.rigid_parts.push_back(face.parts[p].name);
    }
  }
  int morph_node = -1;
  if (!morph_prims.empty()) {
    json mesh = {{"name", "face"}, {"primitives", morph_prims}};
    if (nk > 0) {
      mesh["weights"] = std::vector<float>(static_cast<size_t>(nk), 0.0f);
      mesh["extras"] = {{"targetNames", target_names}};
      if (!target_weights.empty()) mesh["extras"]["targetWeights"] = target_weights;
    }
    meshes.push_back(mesh);
    nodes.push_back({{"name", "face"}, {"mesh", meshes.size() - 1}});
    morph_node = static_cast<int>(nodes.size()) - 1;
    head_children.push_back(morph_node);
  }
  if (!static_prims.empty()) {
    meshes.push_back({{"name", "static"}, {"primitives", static_prims}});
    nodes.push_back({{"name", "static"}, {"mesh", meshes.size() - 1}});
    head_children.push_back(nodes.size() - 1);
  }
  // head (rotation about the pivot) -> head_local (translation -pivot) -> the parts.
  nodes.push_back({{"name", "head_local"},
                   {"translation", {-pivot.x(), -pivot.y(), -pivot.z()}},
                   {"children", head_children}});
  const int head_local = static_cast<int>(nodes.size()) - 1;
  nodes.push_back({{"name", "head"},
                   {"translation", {pivot.x(), pivot.y(), pivot.z()}},
                   {"children", json::array({head_local})}});
  const int head = static_cast<int>(nodes.size()) - 1;
  const double metres = scale_mm / 1000;
  nodes.push_back({{"name", face.name.empty() ? "m4face" : face.name},
                   {"scale", {metres, metres, metres}},
                   {"children", json::array({head})}});
  const int root = static_cast<int>(nodes.size()) - 1;

  // ---- The animation: keys at the frame times plus the end time. ----
  json samplers = json::array(), channels = json::array();
  std::vector<float> keys(times.begin(), times.end());
  keys.push_back(static_cast<float>(duration));
  for (size_t i = 1; i < keys.size(); ++i)  // float rounding must not make equal keys
    if (!(keys[i] > keys[i - 1])) keys[i] = std::nextafter(keys[i - 1], 1e30f);
  const int input = b.floats(keys, 1, "SCALAR", -1, true);
  auto channel = [&](int node, const char* what, const std::vector<float>& out, int comps,
                     const char* type) {
    samplers.push_back({{"input", input},
                        {"output", b.floats(out, comps, type, -1, false)},
                        {"interpolation", "LINEAR"}});
    channels.push_back(
        {{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", what}}}});
  };
  auto quats = [&](const std::vector<Eigen::Quaterniond>& qs) {
    std::vector<float> out;
    for (size_t k = 0; k <= nf; ++k) {
      const Eigen::Quaterniond q = qs[std::min(k, nf - 1)].normalized();
      out.insert(out.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()),
                             static_cast<float>(q.z()), static_cast<float>(q.w())});
    }
    return out;
  };
  bool head_moves = false;
  for (const auto& q : head_q) head_moves = head_moves || std::fabs(q.w()) < 1 - 1e-12;
  if (head_node && head_moves) channel(head, "rotation", quats(head_q), 4, "VEC4");
  for (auto [p, node] : rigid_nodes) {
    std::vector<Eigen::Quaterniond> qs;
    std::vector<float> tr;
    for (size_t k = 0; k < nf; ++k) {
      Eigen::Quaterniond q = fits[p][k].q;
      if (!qs.empty() && q.dot(qs.back()) < 0) q.coeffs() = -q.coeffs();
      qs.push_back(q);
    }
    for (size_t k = 0; k <= nf; ++k) {
      const Eigen::Vector3d& t = fits[p][std::min(k, nf - 1)].t;
      tr.insert(tr.end(),
                {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())});
    }
    channel(node, "rotation", quats(qs), 4, "VEC4");
    channel(node, "translation", tr, 3, "VEC3");
  }
  if (morph_node >= 0 && nk > 0) {
    std::vector<float> out;
    out.reserve((nf + 1) * static_cast<size_t>(nk));
    for (size_t k = 0; k <= nf; ++k)
      for (int i = 0; i < nk; ++i)
        out.push_back(w(static_cast<Eigen::Index>(std::min(k, nf - 1)), i));
    channel(morph_node, "weights", out, 1, "SCALAR");
  }

  json doc = {{"asset", {{"version", "2.0"}, {"generator", "m4face export --gltf"}}},
              {"scene", 0},
              {"scenes", json::array({json{{"name", "m4face"}, {"nodes", json::array({root})}}})},
              {"nodes", nodes},
              {"meshes", meshes},
              {"materials", materials}};
  if (!images.empty()) {
    doc["images"] = images;
    doc["textures"] = textures;
    doc["samplers"] = json::array(
        {json{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}});
  }
  if (!channels.empty())
    doc["animations"] =
        json::array({json{{"name", stream.info().name.empty() ? "fap" : stream.info().name},
                          {"samplers", samplers},
                          {"channels", channels}}});
  while (b.bin().size() % 4) b.bin().push_back(0);
  doc["buffers"] = json::array({json{{"byteLength", b.bin().size()}}});
  doc["bufferViews"] = b.views();
  doc["accessors"] = b.accessors();
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<uint8_t> glb;
  const uint64_t total = 12 + 8 + text.size() + 8 + b.bin().size();
  if (total > 0xFFFFFFFFull)
    return make_error(ErrorKind::kLimitExceeded, "the file would exceed 4 GiB");
  append_u32(glb, 0x46546C67);  // "glTF"
  append_u32(glb, 2);
  append_u32(glb, static_cast<uint32_t>(total));
  append_u32(glb, static_cast<uint32_t>(text.size()));
  append_u32(glb, 0x4E4F534A);  // JSON
  glb.insert(glb.end(), text.begin(), text.end());
  append_u32(glb, static_cast<uint32_t>(b.bin().size()));
  append_u32(glb, 0x004E4942);  // BIN
  glb.insert(glb.end(), b.bin().begin(), b.bin().end());
  if (Status st = write_file(path, glb); !st.ok()) return st;

  rep.frames = static_cast<int64_t>(nf);
  rep.duration_s = duration;
  rep.targets = nk;
  rep.max_error_mm = max_err * scale_mm;
  rep.rms_error_mm = rms_err * scale_mm;
  rep.morph_vertices = static_cast<int64_t>(m);
  rep.bytes = static_cast<int64_t>(glb.size());
  rep.dropped_frames = dropped;
  if (report) *report = rep;
  return {};
}

}  // namespace m4face::interop
