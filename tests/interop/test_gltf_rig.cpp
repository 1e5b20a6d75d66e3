// The per-FAP glTF rig (`export --gltf-targets`, player/interop/src/gltf_rig.h) on the
// default head and every sample stream in ../shared/samples (skipped when either is
// absent): each target's weight, frame by frame, against the function documented in
// mesh.extras.targetWeights (evaluated here from the file's description, not the
// exporter's code); and the rig's vertex error against the player, read back from the
// file (every vertex of every frame), printed per sample and bounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../sanitizer_build.h"
#include "glb_reader.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/routing.h"
#include "m4face/face/face_loader.h"
#include "m4face/fapu/tables.h"
#include "m4face/interop/gltf_export.h"

namespace {

namespace fs = std::filesystem;
using namespace m4face;

class GltfRig : public ::testing::Test {
 protected:
  void SetUp() override {
    samples_ = fs::path(M4FACE_SHARED_DIR) / "samples";
    if (!fs::exists(samples_ / "xface" / "anger.fap")) GTEST_SKIP() << "no " << samples_;
    auto f = face::load_default_face();
    if (!f.ok()) GTEST_SKIP() << "default head not built: " << f.error().to_string();
    face_ = std::make_unique<face::FaceModel>(std::move(*f));
    dir_ = fs::path(M4FACE_BINARY_DIR) / "test_interop_gltf_rig";
    fs::create_directories(dir_);
  }
  // The player with its corrective shapes on (DriverSettings::correctives, the default;
  // set here whatever it is): the rig carries them as targets of their own
  // (rig::add_corrective_targets).
  std::unique_ptr<drive::Driver> driver() {
    drive::DriverSettings ds;
    ds.correctives = true;
    ds.deform.cache_dir = deform::cache_dir_next_to(*face_);
    auto d = drive::Driver::create(*face_, ds);
    EXPECT_TRUE(d.ok());
    return d.ok() ? std::move(*d) : nullptr;
  }
  interop::GltfReport export_rig(const fs::path& stream, const fs::path& out) {
    auto d = driver();
    auto s = codec::open_fap_stream(stream.string());
    EXPECT_TRUE(s.ok());
    interop::GltfSettings gs;
    gs.per_fap_targets = true;
    interop::GltfReport rep;
    Status st = interop::export_gltf(*d, **s, gs, out.string(), &rep);
    EXPECT_TRUE(st.ok()) << st.error().to_string();
    return rep;
  }
  // Each frame's resolved FAP values, as the player resolves the stream, and (when
  // `corrective_weights` is given) the player's weight of each of its corrective shapes in
  // each frame, shape count per frame.
  std::vector<drive::FapValues> resolved(const fs::path& stream,
                                         std::vector<double>* corrective_weights = nullptr) {
    auto d = driver();
    auto s = codec::open_fap_stream(stream.string());
    EXPECT_TRUE(s.ok());
    std::vector<float> pos(face_->vertex_count() * 3);
    codec::FapFrame f;
    std::vector<drive::FapValues> out;
    while ((*s)->next(f).value()) {
      d->apply(f, pos, {});
      out.push_back(d->resolved());
      if (corrective_weights) {
        const auto w = d->deformer().corrective_weights();
        corrective_weights->insert(corrective_weights->end(), w.begin(), w.end());
      }
    }
    return out;
  }
  struct RigError {
    double max_mm = 0, rms_mm = 0;
    size_t frames = 0, count = 0, worst_frame = 0, worst_vertex = 0;
  };
  // The rig's error against the player: every vertex of every frame, the pose read from
  // the file `g` (the reader applies nodes and morph weights itself) against the player's
  // positions for `stream`.
  RigError rig_error(const test::Glb& g, const fs::path& stream) {
    const double to_model = 1000 / face_->unit_mm;  // the file is in metres
    auto d = driver();
    auto s = codec::open_fap_stream(stream.string());
    EXPECT_TRUE(s.ok());
    RigError r;
    if (!s.ok()) return r;
    std::vector<float> pos(face_->vertex_count() * 3);
    codec::FapFrame f;
    double worst = 0, sum = 0;
    size_t k = 0;
    while ((*s)->next(f).value()) {
      d->apply(f, pos, {});
      for (const auto& [mat, v] : g.pose(k)) {
        const face::Part& part = face_->parts[static_cast<size_t>(mat)];
        for (size_t i = 0; i + 2 < v.size(); i += 3) {
          double d2 = 0;
          for (size_t c = 0; c < 3; ++c) {
            const double e = v[i + c] * to_model - pos[part.first_vertex * 3 + i + c];
            d2 += e * e;
          }
          if (d2 > worst) {
            worst = d2;
            r.worst_frame = k;
            r.worst_vertex = part.first_vertex + i / 3;
          }
          sum += d2;
          ++r.count;
        }
      }
      ++k;
    }
    r.frames = k;
    r.max_mm = std::sqrt(worst) * face_->unit_mm;
    r.rms_mm = r.count ? std::sqrt(sum / static_cast<double>(r.count)) * face_->unit_mm : 0;
    return r;
  }
  // The face node's weights channel output in `g`: (keys) x (targets).
  static std::vector<float> weights_of(const test::Glb& g, int* accessor = nullptr) {
    int face_node = -1;
    for (size_t i = 0; i < g.doc["nodes"].size(); ++i)
      if (g.doc["nodes"][i].value("name", "") == "face") face_node = static_cast<int>(i);
    for (const auto& c : g.doc["animations"][0]["channels"])
      if (c["target"]["node"] == face_node && c["target"]["path"] == "weights") {
        const int a =
            g.doc["animations"][0]["samplers"][c["sampler"].get<size_t>()]["output"].get<int>();
        if (accessor) *accessor = a;
        return g.floats(a);
      }
    return {};
  }
  static const nlohmann::json& face_mesh(const test::Glb& g) {
    for (const auto& m : g.doc["meshes"])
      if (m["name"] == "face") return m;
    throw std::runtime_error("no face mesh");
  }
  fs::path samples_, dir_;
  std::unique_ptr<face::FaceModel> face_;
};

// The weight function a target's description gives, evaluated from the description alone.
double documented_weight(const nlohmann::json& doc, const drive::FapValues& v) {
  auto value = [&](int fap) {
    const double x = v.get(fap);
    return fapu::fap(fap).unidirectional ? std::max(x, 0.0) : x;
  };
  const std::string kind = doc["kind"];
  if (kind == "fap") return value(doc["faps"][0].get<int>());
  if (kind == "lip_corner_push") {
    // deformer.cpp keep_lip_corners_apart, in the corners' outward displacements.
    auto sum = [&](const char* faps, const char* coefs) {
      const auto f = doc[faps].get<std::vector<int>>();
      const auto c = doc[coefs].get<std::vector<double>>();
      EXPECT_EQ(f.size(), c.size());
      double s = 0;
      for (size_t i = 0; i < c.size(); ++i) s += c[i] * value(f[i]);
      return s;
    };
    const double o = sum("outer_faps", "outer_coefficients");
    const double i = sum("inner_faps", "inner_coefficients");
    const double g = doc["gap"].get<double>(), d = i - o - g / 2, h = g / 4;
    const double push = d <= -h ? 0 : d >= h ? d : (d + h) * (d + h) / (4 * h);
    const double cause = std::max(-o, 0.0) + std::max(i, 0.0);
    if (!(cause > 0)) return 0;
    return push * (doc["moves"] == "outer" ? std::max(i, 0.0) : std::max(-o, 0.0)) / cause;
  }
  if (kind == "jaw_lip_share") {
    const auto faps = doc["faps"].get<std::vector<int>>();
    const auto c = doc["coefficients"].get<std::vector<double>>();
    EXPECT_EQ(faps.size(), c.size() + 1);
    EXPECT_EQ(faps.back(), 3);  // open_jaw last
    double u = 0;
    for (size_t i = 0; i < c.size(); ++i) u += c[i] * value(faps[i]);
    return std::min(std::max(-u, 0.0), doc["jaw_coefficient"].get<double>() * value(3));
  }
  ADD_FAILURE() << "unknown kind " << kind;
  return 0;
}

TEST_F(GltfRig, EveryWeightFollowsItsDocumentedFunction) {
  for (const char* name : {"xface/anger.fap", "xface/fear.fap", "vreng/jag.fap"}) {
    const fs::path stream = samples_ / name;
    const fs::path out = dir_ / (fs::path(name).stem().string() + "_weights.glb");
    const auto rep = export_rig(stream, out);
    const test::Glb g = test::Glb::read(out.string());
    const nlohmann::json& mesh = face_mesh(g);
    const auto names = mesh["extras"]["targetNames"].get<std::vector<std::string>>();
    const nlohmann::json& docs = mesh["extras"]["targetWeights"];
    ASSERT_EQ(docs.size(), names.size());
    ASSERT_EQ(static_cast<int>(names.size()), rep.targets);
    // The weights channel of the face node.
    const std::vector<float> weights = weights_of(g);
    std::vector<double> player;  // the player's weight of each corrective shape per frame
    const std::vector<drive::FapValues> values = resolved(stream, &player);
    ASSERT_EQ(weights.size(), (values.size() + 1) * names.size());  // + the end key
    ASSERT_FALSE(values.empty());
    const size_t shapes = player.size() / values.size();
    ASSERT_EQ(player.size(), shapes * values.size());
    int correctives = 0, corners = 0, active = 0, shape_targets = 0, shapes_used = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string kind = docs[i]["kind"];
      EXPECT_FALSE(docs[i]["formula"].get<std::string>().empty());
      if (kind == "lip_corner_push") ++corners;
      if (kind == "jaw_lip_share") {
        ++correctives;
        EXPECT_EQ(names[i].rfind("open_jaw_x_", 0), 0u) << names[i];
      }
      bool used = false;
      if (kind == "corrective") {
        // The player's corrective shapes, in the player's order after the other targets:
        // each weight is the player's own in that frame.
        const size_t shape = static_cast<size_t>(shape_targets++);
        ASSERT_LT(shape, shapes) << names[i];
        EXPECT_EQ(names[i].rfind("corrective:", 0), 0u) << names[i];
        const char sign = names[i].back();
        EXPECT_TRUE(sign == '+' || sign == '-') << names[i];
        for (size_t k = 0; k <= values.size(); ++k) {
          const double want = player[std::min(k, values.size() - 1) * shapes + shape];
          const double got = weights[k * names.size() + i];
          EXPECT_NEAR(got, want, 1e-6 * std::max(1.0, std::fabs(want)))
              << name << " " << names[i] << " key " << k;
          used = used || got != 0;
        }
        shapes_used += used;
        continue;
      }
      for (size_t k = 0; k <= values.size(); ++k) {
        const double want = documented_weight(docs[i], values[std::min(k, values.size() - 1)]);
        const double got = weights[k * names.size() + i];
        EXPECT_NEAR(got, want, 1e-4 * std::max(1.0, std::fabs(want)))
            << name << " " << names[i] << " key " << k;
        used = used || got != 0;
      }
      active += kind != "fap" && used;
    }
    // One target per corrective shape of the player, and some of them act in the stream.
    EXPECT_EQ(static_cast<size_t>(shape_targets), shapes) << name;
    EXPECT_GT(shapes, 0u) << name;
    EXPECT_GT(shapes_used, 0) << name;
    // One corrective per lower-lip point a lip FAP moves (the default head: 2.3, 8.2, 8.7,
    // 8.8 inner and outer, 2.8, 2.9 and 2.10).
    EXPECT_EQ(correctives, 7) << name;
    // Two per lip-corner pair (the outer corner's push outward, the inner one's inward).
    EXPECT_EQ(corners, 4) << name;
    std::printf(
        "%s: %zu targets, %d + %d correctives, %d of them non-zero in some frame; %d corrective "
        "shapes, %d of them non-zero in some frame\n",
        name, names.size(), correctives, corners, active, shape_targets, shapes_used);
    if (std::string(name) != "vreng/jag.fap") {
      EXPECT_GT(active, 0) << name;
    }
  }
}

// A stream made to exercise the jaw and lower-lip rule: open_jaw rising to 800 MNS units
// with the lower lip's inner and outer raise FAPs (5, 10, 11, 52, 57, 58) dropping the lip
// now further than the jaw (-60 k), now less far (-20 k), so that the drop and the carry
// take turns. A linear rig cannot follow (16.9 mm without the correctives); with them
// what is left is the jaw's arc against its linear target (measured 1.74 mm).
TEST_F(GltfRig, JawAndLowerLipRuleIsHeld) {
  const fs::path stream = dir_ / "jawlip.fap";
  {
    std::ofstream out(stream);
    out << "2.1 jawlip 25 21\n";
    for (int k = 0; k < 21; ++k) {
      for (int f = 1; f <= 68; ++f)
        out << (f == 3 || f == 5 || f == 10 || f == 11 || f == 52 || f == 57 || f == 58 ? 1 : 0)
            << (f < 68 ? " " : "\n");
      out << k << " " << 40 * k;
      for (int i = 0; i < 6; ++i) out << " " << (k % 2 ? -20 * k : -60 * k);
      out << "\n";
    }
  }
  const auto rep = export_rig(stream, dir_ / "jawlip.glb");
  std::printf("jaw and lower lip stream: largest error %.4f mm, rms %.4f mm\n", rep.max_error_mm,
              rep.rms_error_mm);
  EXPECT_EQ(rep.frames, 21);
  EXPECT_LT(rep.max_error_mm, 2.5);
}

// The lip-corner rule: the inner corners stretched (6, 7: 30 k) with the outer ones now
// as far (53, 54), now not at all (the inner corner passes the outer one, which gives way
// outward), now pulled inward (-20 k: the outer passes the inner, which gives way inward).
// Each stretch FAP's probe is pushed by the rule, so a sum of their targets gives way
// twice when both stretch; the correctives hold it (23.5 mm without them, 0.79 with).
TEST_F(GltfRig, LipCornerRuleIsHeld) {
  const fs::path stream = dir_ / "corners.fap";
  {
    std::ofstream out(stream);
    out << "2.1 corners 25 21\n";
    for (int k = 0; k < 21; ++k) {
      for (int f = 1; f <= 68; ++f)
        out << (f == 6 || f == 7 || f == 53 || f == 54 ? 1 : 0) << (f < 68 ? " " : "\n");
      const int outer = k % 3 == 0 ? 30 * k : k % 3 == 1 ? 0 : -20 * k;
      out << k << " " << 30 * k << " " << 30 * k << " " << outer << " " << outer << "\n";
    }
  }
  const auto rep = export_rig(stream, dir_ / "corners.glb");
  std::printf("lip corner stream: largest error %.4f mm, rms %.4f mm\n", rep.max_error_mm,
              rep.rms_error_mm);
  EXPECT_EQ(rep.frames, 21);
  EXPECT_LT(rep.max_error_mm, 1.0);
}

// The rig's error against the player on every sample: every vertex of every frame, the
// pose read from the file (the reader applies nodes and morph weights itself) against the
// player's positions. Figures: largest and rms vertex distance per sample, and their
// median and maximum over the samples.
TEST_F(GltfRig, ErrorOnEverySample) {
  std::vector<fs::path> streams;
  for (const auto& e : fs::recursive_directory_iterator(samples_))
    if (e.path().extension() == ".fap") streams.push_back(e.path());
  std::sort(streams.begin(), streams.end());
  ASSERT_FALSE(streams.empty());
  // In the sanitizer build (tests/sanitizer_build.h) every 8th sample in sorted order, 2
  // of the 15, one from each producer (vreng/anger, xface/beg; each ~34 s there, 4 took
  // 136 s): each goes through the same exporter, glTF reader and comparison, the samples
  // differing in their FAP values, not in the code they reach (test_fap_samples reads
  // every sample there).
  if (kSanitizerBuild) {
    std::vector<fs::path> every_8th;
    for (size_t i = 0; i < streams.size(); i += 8) every_8th.push_back(streams[i]);
    streams = every_8th;
  }
  std::vector<double> maxima, rmss;
  std::printf("%-18s %7s %6s %9s %9s %9s %10s  %s\n", "sample", "frames", "targets", "max mm",
              "rms mm", "exporter", "bytes", "where (frame, region)");
  for (const fs::path& stream : streams) {
    const std::string name =
        stream.parent_path().filename().string() + "/" + stream.stem().string();
    const fs::path out =
        dir_ / (stream.parent_path().filename().string() + "_" + stream.stem().string() + ".glb");
    const auto rep = export_rig(stream, out);
    const test::Glb g = test::Glb::read(out.string());
    const RigError r = rig_error(g, stream);
    ASSERT_EQ(static_cast<int64_t>(r.frames), rep.frames) << name;
    ASSERT_EQ(r.count, r.frames * face_->vertex_count()) << name;
    const double mx = r.max_mm, rms = r.rms_mm;
    std::printf("%-18s %7zu %6d %9.4f %9.4f %9.4f %10lld  %zu %s\n", name.c_str(), r.frames,
                rep.targets, mx, rms, rep.max_error_mm, static_cast<long long>(rep.bytes),
                r.worst_frame,
                std::string(face::region_name(face_->vertex_region[r.worst_vertex])).c_str());
    // The exporter's own figure is the same measurement (float rounding apart).
    EXPECT_NEAR(mx, rep.max_error_mm, 0.01) << name;
    // What is left (measured with the corrective shapes on: 0.08-3.18 mm, rms
    // 0.003-0.132 mm) is the eyelids' rotation, the jaw's arc, the eye clearance and the
    // frame's fold guard against their linear targets.
    EXPECT_LT(mx, 4.5) << name;
    EXPECT_LT(rms, 0.2) << name;
    maxima.push_back(mx);
    rmss.push_back(rms);
  }
  auto median = [](std::vector<double> x) {
    std::sort(x.begin(), x.end());
    const size_t n = x.size();
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
  };
  std::printf(
      "over %zu samples: largest error median %.4f mm, maximum %.4f mm; rms median %.4f mm, "
      "maximum %.4f mm\n",
      maxima.size(), median(maxima), *std::max_element(maxima.begin(), maxima.end()), median(rmss),
      *std::max_element(rmss.begin(), rmss.end()));
}

// The corrective-shape targets carry what the player's corrective shapes add. A stream
// of every low-level FAP the rig has a target for alone at each end of its standard range
// (one frame each): there each input is alone at its limit, where its shape weighs 1 and
// the player ends where the fold guard alone would. With the corrective targets the rig's
// rms error is within ErrorOnEverySample's bound and its largest a third of what it is
// with their weights zeroed, which is outside both of that test's bounds (so zeroed or
// missing weights fail here; EveryWeightFollowsItsDocumentedFunction checks every weight
// against the player's frame by frame).
TEST_F(GltfRig, CorrectiveTargetsCarryThePlayersShapes) {
  const fs::path stream = dir_ / "limits.fap";
  {
    // The FAPs that translate skin (the jaw's, the eyelids', the eyeballs' and the head's
    // rotations and the tongue's bending have linear targets that miss their arcs at the
    // limits, whatever the correctives do, and the cheek raises 41 and 42 push the lower
    // lids into the eye clearance, which the rig does not hold either).
    std::vector<int> faps;
    for (int f = 4; f <= fapu::kNumFaps; ++f)
      if ((f < 14 || f > 30) && (f < 41 || f > 50)) faps.push_back(f);
    std::ofstream out(stream);
    out << "2.1 limits 25 " << 2 * faps.size() << "\n";
    int k = 0;
    for (int f : faps)
      for (int sign : {1, -1}) {  // every FAP sent, the others 0
        for (int g = 1; g <= 68; ++g) out << (g >= 3 ? 1 : 0) << (g < 68 ? " " : "\n");
        out << k++;
        for (int g = 3; g <= 68; ++g)
          out << " " << (g == f ? static_cast<int>(sign * drive::standard_range(f)) : 0);
        out << "\n";
      }
  }
  const fs::path out = dir_ / "limits.glb";
  export_rig(stream, out);
  test::Glb g = test::Glb::read(out.string());
  const RigError with = rig_error(g, stream);
  // Zero every corrective-shape target's weight in the file's weights animation.
  const nlohmann::json& mesh = face_mesh(g);
  const auto names = mesh["extras"]["targetNames"].get<std::vector<std::string>>();
  const nlohmann::json docs = mesh["extras"]["targetWeights"];
  int accessor = -1;
  std::vector<float> weights = weights_of(g, &accessor);
  ASSERT_GE(accessor, 0);
  ASSERT_EQ(weights.size() % names.size(), 0u);
  size_t zeroed = 0;
  for (size_t k = 0; k < weights.size() / names.size(); ++k)
    for (size_t i = 0; i < names.size(); ++i)
      if (docs[i]["kind"] == "corrective" && weights[k * names.size() + i] != 0) {
        weights[k * names.size() + i] = 0;
        ++zeroed;
      }
  ASSERT_GT(zeroed, 0u);
  const auto& a = g.doc["accessors"][static_cast<size_t>(accessor)];
  const auto& v = g.doc["bufferViews"][a["bufferView"].get<size_t>()];
  const size_t off = v.value("byteOffset", size_t{0}) + a.value("byteOffset", size_t{0});
  std::memcpy(&g.bin.at(off), weights.data(), weights.size() * sizeof(float));
  const RigError without = rig_error(g, stream);
  std::printf(
      "every FAP at its limits: rig with its corrective-shape targets %.4f mm (rms %.4f), with "
      "their %zu non-zero weights zeroed %.4f mm (rms %.4f)\n",
      with.max_mm, with.rms_mm, zeroed, without.max_mm, without.rms_mm);
  // Measured: 4.90 mm (rms 0.025) with them, at the forehead at raise_l_m_eyebrow's
  // lower limit, what the rig misses there besides the shapes; 24.1 mm (rms 0.258)
  // without. The bounds are ErrorOnEverySample's.
  EXPECT_LT(with.rms_mm, 0.2);
  EXPECT_LT(with.max_mm, without.max_mm / 3);
  EXPECT_GT(without.max_mm, 4.5);
  EXPECT_GT(without.rms_mm, 0.2);
}

}  // namespace
