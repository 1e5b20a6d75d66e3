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
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../sanitizer_build.h"
#include "glb_reader.h"
#include "m4face/codec/stream.h"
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
  std::unique_ptr<drive::Driver> driver() {
    drive::DriverSettings ds;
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
  // Each frame's resolved FAP values, as the player resolves the stream.
  std::vector<drive::FapValues> resolved(const fs::path& stream) {
    auto d = driver();
    auto s = codec::open_fap_stream(stream.string());
    EXPECT_TRUE(s.ok());
    std::vector<float> pos(face_->vertex_count() * 3);
    codec::FapFrame f;
    std::vector<drive::FapValues> out;
    while ((*s)->next(f).value()) {
      d->apply(f, pos, {});
      out.push_back(d->resolved());
    }
    return out;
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
    int face_node = -1;
    for (size_t i = 0; i < g.doc["nodes"].size(); ++i)
      if (g.doc["nodes"][i].value("name", "") == "face") face_node = static_cast<int>(i);
    std::vector<float> weights;
    for (const auto& c : g.doc["animations"][0]["channels"])
      if (c["target"]["node"] == face_node && c["target"]["path"] == "weights")
        weights =
            g.floats(g.doc["animations"][0]["samplers"][c["sampler"].get<size_t>()]["output"]);
    const std::vector<drive::FapValues> values = resolved(stream);
    ASSERT_EQ(weights.size(), (values.size() + 1) * names.size());  // + the end key
    int correctives = 0, corners = 0, active = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string kind = docs[i]["kind"];
      EXPECT_FALSE(docs[i]["formula"].get<std::string>().empty());
      if (kind == "lip_corner_push") ++corners;
      if (kind == "jaw_lip_share") {
        ++correctives;
        EXPECT_EQ(names[i].rfind("open_jaw_x_", 0), 0u) << names[i];
      }
      bool used = false;
      for (size_t k = 0; k <= values.size(); ++k) {
        const double want = documented_weight(docs[i], values[std::min(k, values.size() - 1)]);
        const double got = weights[k * names.size() + i];
        EXPECT_NEAR(got, want, 1e-4 * std::max(1.0, std::fabs(want)))
            << name << " " << names[i] << " key " << k;
        used = used || got != 0;
      }
      active += kind != "fap" && used;
    }
    // One corrective per lower-lip point a lip FAP moves (the default head: 2.3, 8.2, 8.7,
    // 8.8 inner and outer, 2.8, 2.9 and 2.10).
    EXPECT_EQ(correctives, 7) << name;
    // Two per lip-corner pair (the outer corner's push outward, the inner one's inward).
    EXPECT_EQ(corners, 4) << name;
    std::printf("%s: %zu targets, %d + %d correctives, %d of them non-zero in some frame\n", name,
                names.size(), correctives, corners, active);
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
  // In the sanitizer build (tests/sanitizer_build.h) every 4th sample in sorted order, 4
  // of the 16 from both producers (vreng/anger, vreng/joy, xface/beg, xface/hate): each
  // goes through the same exporter, glTF reader and comparison, the samples differing in
  // their FAP values, not in the code they reach (test_fap_samples reads every sample
  // there).
  if (kSanitizerBuild) {
    std::vector<fs::path> every_4th;
    for (size_t i = 0; i < streams.size(); i += 4) every_4th.push_back(streams[i]);
    streams = every_4th;
  }
  std::vector<double> maxima, rmss;
  const double to_model = 1000 / face_->unit_mm;  // the file is in metres
  std::printf("%-18s %7s %6s %9s %9s %9s %10s  %s\n", "sample", "frames", "targets", "max mm",
              "rms mm", "exporter", "bytes", "where (frame, region)");
  for (const fs::path& stream : streams) {
    const std::string name =
        stream.parent_path().filename().string() + "/" + stream.stem().string();
    const fs::path out =
        dir_ / (stream.parent_path().filename().string() + "_" + stream.stem().string() + ".glb");
    const auto rep = export_rig(stream, out);
    const test::Glb g = test::Glb::read(out.string());
    auto d = driver();
    auto s = codec::open_fap_stream(stream.string());
    ASSERT_TRUE(s.ok());
    std::vector<float> pos(face_->vertex_count() * 3);
    codec::FapFrame f;
    double worst = 0, sum = 0;
    size_t count = 0, k = 0, worst_frame = 0, worst_vertex = 0;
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
            worst_frame = k;
            worst_vertex = part.first_vertex + i / 3;
          }
          sum += d2;
          ++count;
        }
      }
      ++k;
    }
    ASSERT_EQ(static_cast<int64_t>(k), rep.frames) << name;
    ASSERT_EQ(count, k * face_->vertex_count()) << name;
    const double mx = std::sqrt(worst) * face_->unit_mm,
                 rms = std::sqrt(sum / count) * face_->unit_mm;
    std::printf("%-18s %7zu %6d %9.4f %9.4f %9.4f %10lld  %zu %s\n", name.c_str(), k, rep.targets,
                mx, rms, rep.max_error_mm, static_cast<long long>(rep.bytes), worst_frame,
                std::string(face::region_name(face_->vertex_region[worst_vertex])).c_str());
    // The exporter's own figure is the same measurement (float rounding apart).
    EXPECT_NEAR(mx, rep.max_error_mm, 0.01) << name;
    // What is left (measured: 0.40-4.07 mm, rms 0.008-0.144 mm) is the eyelids' rotation,
    // the jaw's arc and the fold guard against their linear targets.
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

}  // namespace
