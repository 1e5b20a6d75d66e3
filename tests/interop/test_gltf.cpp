// glTF export on the default head and real sample streams (skipped when either is
// absent): the poses read back from the file against the OBJ poses `m4face export`
// writes, timing, the per-FAP rig, and loading through Assimp.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "glb_reader.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/interop/gltf_export.h"

namespace {

namespace fs = std::filesystem;
using namespace m4face;

int cli(const std::string& args) {
  const std::string cmd = std::string(M4FACE_CLI_PATH) + " " + args + " 2>/dev/null";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::vector<double> obj_vertices(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::vector<double> v;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream ss(line.substr(2));
    double x, y, z;
    ss >> x >> y >> z;
    v.insert(v.end(), {x, y, z});
  }
  return v;
}

class Gltf : public ::testing::Test {
 protected:
  void SetUp() override {
    sample_ = fs::path(M4FACE_SHARED_DIR) / "samples" / "xface" / "anger.fap";
    if (!fs::exists(sample_)) GTEST_SKIP() << "no " << sample_;
    auto f = face::load_default_face();
    if (!f.ok()) GTEST_SKIP() << "default head not built: " << f.error().to_string();
    face_ = std::make_unique<face::FaceModel>(std::move(*f));
    dir_ = fs::path(M4FACE_BINARY_DIR) / "test_interop_gltf" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // Exports `stream` in-process (the same code the CLI runs).
  interop::GltfReport export_to(const fs::path& stream, const fs::path& out,
                                interop::GltfSettings gs = {}) {
    drive::DriverSettings ds;
    ds.deform.cache_dir = deform::cache_dir_next_to(*face_);
    auto driver = drive::Driver::create(*face_, ds);
    EXPECT_TRUE(driver.ok());
    auto s = codec::open_fap_stream(stream.string());
    EXPECT_TRUE(s.ok());
    interop::GltfReport rep;
    Status st = interop::export_gltf(**driver, **s, gs, out.string(), &rep);
    EXPECT_TRUE(st.ok()) << st.error().to_string();
    return rep;
  }
  // The largest distance (mm) between the glTF pose at key k and the OBJ of frame k.
  double pose_error_mm(const test::Glb& g, int64_t k) {
    const fs::path obj = dir_ / ("f" + std::to_string(k) + ".obj");
    EXPECT_EQ(
        cli("export " + sample_.string() + " --frame " + std::to_string(k) + " -o " + obj.string()),
        0);
    const std::vector<double> ref = obj_vertices(obj);
    EXPECT_EQ(ref.size(), face_->vertex_count() * 3);
    const auto pose = g.pose(static_cast<size_t>(k));
    const double to_model = 1000 / face_->unit_mm;  // the file is in metres
    double worst = 0;
    size_t seen = 0;
    for (const auto& [mat, v] : pose) {
      const face::Part& part = face_->parts[static_cast<size_t>(mat)];
      EXPECT_EQ(v.size(), part.vertex_count * 3u);
      for (size_t i = 0; i < v.size(); ++i) {
        const double d = v[i] * to_model - ref[part.first_vertex * 3 + i];
        worst = std::max(worst, std::fabs(d));
      }
      seen += v.size() / 3;
    }
    EXPECT_EQ(seen, face_->vertex_count());
    return worst * face_->unit_mm;
  }
  fs::path sample_, dir_;
  std::unique_ptr<face::FaceModel> face_;
};

// Every vertex within the bound (0.5 mm per vertex, as a distance; compared here per
// coordinate) of the OBJ pose, plus float rounding (1e-3 mm).
TEST_F(Gltf, PosesMatchTheObjExportWithinTheBound) {
  const fs::path out = dir_ / "anger.glb";
  const auto rep = export_to(sample_, out);
  EXPECT_GT(rep.targets, 0);
  EXPECT_LE(rep.max_error_mm, 0.5);
  EXPECT_EQ(rep.frames, 108);
  const test::Glb g = test::Glb::read(out.string());
  for (int64_t k : {0, 30, 60, 107}) {
    const double e = pose_error_mm(g, k);
    std::printf("frame %lld: largest coordinate difference from the OBJ %.4f mm\n",
                static_cast<long long>(k), e);
    EXPECT_LE(e, 0.5 + 1e-3) << "frame " << k;
  }
  // Eyeballs and teeth are nodes of their own.
  EXPECT_FALSE(rep.rigid_parts.empty());
}

TEST_F(Gltf, KeysAreTheFrameTimesAndTheDurationIsKept) {
  const fs::path out = dir_ / "anger.glb";
  const auto rep = export_to(sample_, out);
  auto s = codec::open_fap_stream(sample_.string());
  ASSERT_TRUE(s.ok());
  drive::FrameClock clock((*s)->info().fps);
  codec::FapFrame f;
  std::vector<double> times;
  while ((*s)->next(f).value()) times.push_back(clock.time_of(f));
  const test::Glb g = test::Glb::read(out.string());
  const std::vector<float> keys = g.keys();
  ASSERT_EQ(keys.size(), times.size() + 1);
  for (size_t k = 0; k < times.size(); ++k) EXPECT_NEAR(keys[k], times[k], 1e-6);
  const double duration = times.back() + 1 / clock.fps();
  EXPECT_NEAR(keys.back(), duration, 1e-6);
  EXPECT_NEAR(rep.duration_s, duration, 1e-9);
  // Every sampler of the animation shares those keys.
  for (const auto& smp : g.doc["animations"][0]["samplers"])
    EXPECT_EQ(smp["input"], g.doc["animations"][0]["samplers"][0]["input"]);
}

TEST_F(Gltf, ResampledAtAnotherRate) {
  const fs::path out = dir_ / "anger10.glb";
  interop::GltfSettings gs;
  gs.fps = 10;
  const auto rep = export_to(sample_, out, gs);
  const test::Glb g = test::Glb::read(out.string());
  const std::vector<float> keys = g.keys();
  EXPECT_EQ(rep.frames, 44);  // k / 10 < 108 / 25
  ASSERT_EQ(keys.size(), 45u);
  EXPECT_NEAR(keys[1], 0.1, 1e-6);
  EXPECT_NEAR(keys.back(), 108.0 / 25, 1e-6);
}

TEST_F(Gltf, TighterBoundNeedsMoreTargets) {
  interop::GltfSettings loose, tight;
  loose.max_error_mm = 1.0;
  tight.max_error_mm = 0.1;
  const auto a = export_to(sample_, dir_ / "loose.glb", loose);
  const auto b = export_to(sample_, dir_ / "tight.glb", tight);
  EXPECT_LE(a.max_error_mm, 1.0);
  EXPECT_LE(b.max_error_mm, 0.1);
  EXPECT_LT(a.targets, b.targets);
}

TEST_F(Gltf, PerFapTargetsAreNamedAndDrivenByTheFapValues) {
  const fs::path out = dir_ / "fap.glb";
  interop::GltfSettings gs;
  gs.per_fap_targets = true;
  const auto rep = export_to(sample_, out, gs);
  const test::Glb g = test::Glb::read(out.string());
  const nlohmann::json* mesh = nullptr;
  for (const auto& m : g.doc["meshes"])
    if (m["name"] == "face") mesh = &m;
  ASSERT_NE(mesh, nullptr);
  const auto names = (*mesh)["extras"]["targetNames"].get<std::vector<std::string>>();
  EXPECT_EQ(static_cast<int>(names.size()), rep.targets);
  EXPECT_NE(std::find(names.begin(), names.end(), "open_jaw"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "raise_l_cornerlip"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "head_yaw"), names.end());  // a node
  // The rig stays close to the player (its error is reported, not bounded by the
  // exporter). The player's jaw and lower-lip rule and its lip-corner rule (docs/method.md
  // §4) are held by the rig's corrective targets (test_gltf_rig.cpp), and so are the
  // player's corrective shapes: measured 0.23 mm on this sample with the shapes on (0.94
  // with them off; 1.74 with them on before the rig had targets for them).
  EXPECT_LT(rep.max_error_mm, 1.5);
  EXPECT_GT(rep.max_error_mm, 0.0);
}

TEST_F(Gltf, LoadsThroughAssimpWithTheSameVertexCount) {
  const fs::path out = dir_ / "anger.glb";
  export_to(sample_, out);
  Assimp::Importer imp;
  const aiScene* scene = imp.ReadFile(out.string(), 0);
  ASSERT_NE(scene, nullptr) << imp.GetErrorString();
  size_t vertices = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) vertices += scene->mMeshes[i]->mNumVertices;
  EXPECT_EQ(vertices, face_->vertex_count());
  EXPECT_GE(scene->mNumAnimations, 1u);
  // The morphing mesh carries its targets.
  unsigned with_targets = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i)
    with_targets += scene->mMeshes[i]->mNumAnimMeshes > 0;
  EXPECT_GT(with_targets, 0u);
}

TEST_F(Gltf, CliWritesAndRejectsBadUsage) {
  const fs::path out = dir_ / "cli.glb";
  EXPECT_EQ(cli("export " + sample_.string() + " --gltf " + out.string()), 0);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
  EXPECT_EQ(cli("export " + sample_.string() + " --gltf " + out.string() + " -o x.obj"), 2);
  EXPECT_EQ(cli("export " + sample_.string() + " --gltf " + out.string() + " --gltf-max-error 0"),
            2);
  // A bound that cannot be met with one target fails and leaves nothing behind.
  const fs::path no = dir_ / "no.glb";
  EXPECT_EQ(cli("export " + sample_.string() + " --gltf " + no.string() +
                " --gltf-max-error 0.001 --gltf-max-targets 1"),
            1);
  EXPECT_FALSE(fs::exists(no));
}

}  // namespace
