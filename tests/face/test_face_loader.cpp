// Face files: mesh formats, the JSON face description, frame conversion and validation.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "face_checks.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace m4face::face {
namespace {

namespace fs = std::filesystem;

// A 2x2 red RGB PNG.
const unsigned char kRedPng[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x02, 0x00, 0x00, 0x00, 0xfd, 0xd4, 0x9a,
    0x73, 0x00, 0x00, 0x00, 0x09, 0x70, 0x48, 0x59, 0x73, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x01, 0x00, 0x4f, 0x25, 0xc4, 0xd6, 0x00, 0x00, 0x00, 0x10, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c,
    0x63, 0xf8, 0xcb, 0xc0, 0x00, 0x44, 0x0c, 0x10, 0x0a, 0x00, 0x1f, 0xae, 0x03, 0xf5, 0xf6, 0x18,
    0x2a, 0x59, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

class FaceFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("m4face_face_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

  // The procedural head's parts as OBJ files (one per part), and a description naming
  // them with every feature point as a vertex of its part; `transform` maps MPEG-4
  // coordinates to the file's.
  std::string write_head(const std::string& axes_json, double (*fx)(const float*),
                         double (*fy)(const float*), double (*fz)(const float*),
                         bool flip_winding = false) {
    const FaceModel h = make_procedural_head();
    std::string parts = "[";
    for (size_t pi = 0; pi < h.parts.size(); ++pi) {
      const Part& p = h.parts[pi];
      std::string obj;
      for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
        const float* q = &h.positions[3 * v];
        obj += "v " + std::to_string(fx(q)) + " " + std::to_string(fy(q)) + " " +
               std::to_string(fz(q)) + "\n";
      }
      for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
        const uint32_t a = h.triangles[3 * t] - p.first_vertex + 1,
                       b = h.triangles[3 * t + 1] - p.first_vertex + 1,
                       c = h.triangles[3 * t + 2] - p.first_vertex + 1;
        obj += "f " + std::to_string(a) + " " + std::to_string(flip_winding ? c : b) + " " +
               std::to_string(flip_winding ? b : c) + "\n";
      }
      write(p.name + ".obj", obj);
      parts += std::string(pi ? "," : "") + "{\"name\":\"" + p.name + "\",\"kind\":\"" +
               std::string(part_kind_name(p.kind)) + "\",\"mesh\":\"" + p.name + ".obj\"}";
    }
    parts += "]";
    std::string fps = "{";
    bool first = true;
    for (size_t i = 0; i < h.feature_points.size(); ++i) {
      const FeaturePoint& fp = h.feature_points[i];
      const std::string name(fapu::feature_points()[i].name);
      fps += first ? "" : ",";
      first = false;
      if (fp.vertex < 0) {
        const float q[3] = {static_cast<float>(fp.position.x), static_cast<float>(fp.position.y),
                            static_cast<float>(fp.position.z)};
        fps += "\"" + name + "\":{\"position\":[" + std::to_string(fx(q)) + "," +
               std::to_string(fy(q)) + "," + std::to_string(fz(q)) + "]}";
      } else {
        const Part& p = h.parts[h.vertex_part[static_cast<size_t>(fp.vertex)]];
        fps += "\"" + name + "\":{\"part\":\"" + p.name + "\",\"vertex\":" +
               std::to_string(static_cast<uint32_t>(fp.vertex) - p.first_vertex) + "}";
      }
    }
    fps += "}";
    return write("face.json", "{\"version\":1,\"name\":\"t\",\"unit_mm\":1," + axes_json +
                                  "\"parts\":" + parts + ",\"feature_points\":" + fps + "}");
  }

  fs::path dir_;
};

double px(const float* q) {
  return q[0];
}
double py(const float* q) {
  return q[1];
}
double pz(const float* q) {
  return q[2];
}
double neg_px(const float* q) {
  return -q[0];
}

void expect_same_geometry(const FaceModel& a, const FaceModel& b, double tol) {
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  for (size_t i = 0; i < a.positions.size(); ++i)
    ASSERT_NEAR(a.positions[i], b.positions[i], tol) << i;
  EXPECT_NEAR(a.fapus.es, b.fapus.es, tol);
  EXPECT_NEAR(a.fapus.mw, b.fapus.mw, tol);
  EXPECT_NEAR(a.fapus.irisd, b.fapus.irisd, tol);
}

TEST_F(FaceFiles, DescriptionWithObjPartsRoundTripsTheProceduralHead) {
  const std::string path = write_head("", px, py, pz);
  std::vector<std::string> warnings;
  LoadOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  auto f = load_face(path, o);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  testing::expect_well_formed(f.value());
  const FaceModel h = make_procedural_head();
  expect_same_geometry(f.value(), h, 1e-3);
  EXPECT_EQ(f->triangles, h.triangles);
  EXPECT_EQ(f->parts.size(), h.parts.size());
  EXPECT_EQ(f->source, path);
  size_t differ = 0;
  for (size_t v = 0; v < h.vertex_count(); ++v) differ += f->vertex_region[v] != h.vertex_region[v];
  EXPECT_LE(differ, h.vertex_count() / 200);
  for (size_t i = 0; i < h.feature_points.size(); ++i)
    EXPECT_EQ(f->feature_points[i].vertex, h.feature_points[i].vertex);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

// A file with z up and the face looking along -y is turned into MPEG-4's frame.
TEST_F(FaceFiles, ConvertsTheCoordinateConvention) {
  // MPEG-4 (x, y, z) written as file (x, -z, y): up = +z, forward = -y.
  const std::string path = write_head(
      "\"up\":\"+z\",\"forward\":\"-y\",", px,
      [](const float* q) { return -static_cast<double>(q[2]); },
      [](const float* q) { return static_cast<double>(q[1]); });
  auto f = load_face(path);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  expect_same_geometry(f.value(), make_procedural_head(), 1e-3);
}

// A mirrored file (the face's left on -x with y up and +z forward) has its x flipped and
// its winding reversed, so that the model is the same face and faces outward.
TEST_F(FaceFiles, ConvertsAMirroredFile) {
  const std::string path = write_head("\"left\":\"-x\",", neg_px, py, pz, true);
  auto f = load_face(path);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  const FaceModel h = make_procedural_head();
  expect_same_geometry(f.value(), h, 1e-3);
  EXPECT_EQ(f->triangles, h.triangles);
}

TEST_F(FaceFiles, PositionsAreSnappedWithAWarning) {
  write("tri.obj", "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 10 10 0\nf 1 2 3\nf 2 4 3\n");
  const std::string path =
      write("face.json", R"({"version":1,"unit_mm":1,"parts":[{"name":"skin","mesh":"tri.obj"}],
    "feature_points":{"9.3":{"part":"skin","position":[9,9.5,1]},"7.1":{"position":[1,2,3]}}})");
  std::vector<std::string> warnings;
  LoadOptions o;
  o.require_feature_points = false;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  auto f = load_face(path, o);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  EXPECT_EQ(f->feature_point("9.3")->vertex, 3);
  EXPECT_EQ(f->feature_point("9.3")->position.x, 10);
  EXPECT_EQ(f->feature_point("7.1")->vertex, -1);
  EXPECT_EQ(f->feature_point("7.1")->position.z, 3);
  bool snapped = false;
  for (const auto& w : warnings)
    snapped |= w.find("9.3: position snapped to vertex 3") != std::string::npos;
  EXPECT_TRUE(snapped);
}

TEST_F(FaceFiles, MeshFormatsThroughOpenMesh) {
  const std::string obj = write("q.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n");
  const std::string off =
      write("q.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n");
  const std::string ply =
      write("q.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n");
  const std::string stl =
      write("q.stl",
            "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
            "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\n"
            "vertex 0 1 0\nendloop\nendfacet\nendsolid q\n");
  for (const auto& [path, tris] : {std::pair{obj, 2u}, {off, 2u}, {ply, 1u}, {stl, 2u}}) {
    auto m = read_mesh_file(path);
    ASSERT_TRUE(m.ok()) << path << ": " << m.error().to_string();
    ASSERT_EQ(m->size(), 1u);
    EXPECT_EQ(m->front().triangles.size(), 3 * tris) << path;
  }
  auto p = read_mesh_file(ply);
  ASSERT_EQ(p->front().colors.size(), 12u);
  EXPECT_FLOAT_EQ(p->front().colors[0], 1.0f);
  EXPECT_FLOAT_EQ(p->front().colors[5], 1.0f);
  EXPECT_FLOAT_EQ(p->front().colors[3], 1.0f);                 // alpha
  EXPECT_EQ(read_mesh_file(stl)->front().vertex_count(), 4u);  // STL corners are merged
}

// PLY and STL as OBJ: a non-finite coordinate or a face index that names no vertex is an
// error naming the file and where (line:column in the text formats, the facet and byte
// offset in binary STL and PLY). Before, OpenMesh loaded "nan" as it is (STL without a word) and
// dropped a PLY face with only the warning "1The reader encountered invalid faces".
TEST_F(FaceFiles, BadPlyAndStlValuesAreErrors) {
  int files = 0;  // each case its own file: the cases are written before any is read
  auto ply = [&](const std::string& body) {
    return write("bad" + std::to_string(++files) + ".ply",
                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                 "end_header\n" +
                     body);
  };
  auto stl = [&](const std::string& v) {
    return write("bad" + std::to_string(++files) + ".stl",
                 "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " + v +
                     "\nvertex 0 1 0\nendloop\nendfacet\nendsolid q\n");
  };
  struct Case {
    std::string path;
    ErrorKind kind;
    int64_t line, column;
    std::string message;
  };
  const std::vector<Case> cases = {
      {ply("0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"), ErrorKind::kInvalid, 11, 3,
       "vertex 1 coordinate y 'nan' is not finite"},
      {ply("0 0 0\n1 0 0\n0 1 -inf\n3 0 1 2\n"), ErrorKind::kInvalid, 12, 5,
       "'-inf' is not finite"},
      {ply("0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), ErrorKind::kOutOfRange, 13, 7,
       "face 0 uses vertex index 3; the file has 3 vertices"},
      {ply("0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"), ErrorKind::kOutOfRange, 13, 5, "vertex index -1"},
      {ply("0 0 0\n1 0 0\n0 1 0\n3 0 999999 2\n"), ErrorKind::kOutOfRange, 13, 5,
       "vertex index 999999"},
      {ply("0 0 0\n1 0 0\n0 1 0\n3 0 1\n"), ErrorKind::kTruncated, 13, -1, "ends inside face 0"},
      {stl("nan 0 0"), ErrorKind::kInvalid, 5, 8, "vertex coordinate 'nan' is not finite"},
      {stl("1 inf 0"), ErrorKind::kInvalid, 5, 10, "'inf' is not finite"},
  };
  for (const Case& c : cases) {
    auto m = read_mesh_file(c.path);
    ASSERT_FALSE(m.ok()) << c.message;
    SCOPED_TRACE(m.error().to_string());
    EXPECT_EQ(m.error().kind, c.kind);
    EXPECT_EQ(m.error().where.file, c.path);
    EXPECT_EQ(m.error().where.line, c.line);
    EXPECT_EQ(m.error().where.column, c.column);
    EXPECT_NE(m.error().message.find(c.message), std::string::npos);
  }
  // Binary STL: 2 facets, the second's third vertex z is NaN.
  std::string bin(80, ' ');
  auto u32 = [&](uint32_t v) { bin.append(reinterpret_cast<const char*>(&v), 4); };
  auto f32 = [&](float v) { bin.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  for (float v : {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) f32(v);
  bin.append(2, '\0');
  for (float v : {0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f}) f32(v);
  f32(std::nanf(""));
  bin.append(2, '\0');
  const std::string good_bin = [&] {
    std::string g = bin;
    const float zero = 0;
    std::memcpy(g.data() + 84 + 50 + 44, &zero, 4);
    return write("good_bin.stl", g);
  }();
  const std::string bad_bin = write("bad_bin.stl", bin);
  auto m = read_mesh_file(bad_bin);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().kind, ErrorKind::kInvalid);
  EXPECT_EQ(m.error().where.file, bad_bin);
  EXPECT_EQ(m.error().where.bit, 8 * (84 + 50 + 44));
  EXPECT_NE(m.error().message.find("facet 1 vertex 2 coordinate z is not finite"),
            std::string::npos)
      << m.error().to_string();
  auto g = read_mesh_file(good_bin);
  ASSERT_TRUE(g.ok()) << g.error().to_string();
  EXPECT_EQ(g->front().triangles.size(), 6u);
  // Binary PLY: the same checks, placed by byte offset.
  auto binary_ply = [&](float y1, int32_t last) {
    std::string b =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n";
    const size_t header = b.size();
    for (float v : {0.f, 0.f, 0.f, 1.f, y1, 0.f, 0.f, 1.f, 0.f})
      b.append(reinterpret_cast<const char*>(&v), 4);
    b += '\3';
    for (int32_t i : {0, 1, last}) b.append(reinterpret_cast<const char*>(&i), 4);
    return std::pair{write("bin" + std::to_string(++files) + ".ply", b), int64_t(header)};
  };
  {
    const auto [nan_ply, header] = binary_ply(std::nanf(""), 2);
    auto n = read_mesh_file(nan_ply);
    ASSERT_FALSE(n.ok());
    EXPECT_EQ(n.error().kind, ErrorKind::kInvalid);
    EXPECT_EQ(n.error().where.bit, 8 * (header + 16)) << n.error().to_string();
    EXPECT_NE(n.error().message.find("vertex 1 coordinate y"), std::string::npos);
    const auto [idx_ply, header2] = binary_ply(0, 3);
    auto i = read_mesh_file(idx_ply);
    ASSERT_FALSE(i.ok());
    EXPECT_EQ(i.error().kind, ErrorKind::kOutOfRange);
    EXPECT_EQ(i.error().where.bit, 8 * (header2 + 36 + 1 + 8)) << i.error().to_string();
    EXPECT_NE(i.error().message.find("face 0 uses vertex index 3"), std::string::npos);
    auto good = read_mesh_file(binary_ply(0, 2).first);
    ASSERT_TRUE(good.ok()) << good.error().to_string();
    EXPECT_EQ(good->front().triangles.size(), 3u);
    // A body cut inside the last index: placed at the value that could not be read.
    const auto [whole, header3] = binary_ply(0, 2);
    std::ifstream in(whole, std::ios::binary);
    std::string cut((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    cut.resize(cut.size() - 2);
    auto t = read_mesh_file(write("bin_cut.ply", cut));
    ASSERT_FALSE(t.ok());
    EXPECT_EQ(t.error().kind, ErrorKind::kTruncated);
    EXPECT_EQ(t.error().where.bit, 8 * (header3 + 36 + 1 + 8)) << t.error().to_string();
    EXPECT_NE(t.error().message.find("ends inside face 0 of 1"), std::string::npos);
  }
  {
    // Big-endian values are read as such: index 3 of 3 vertices is out of range.
    std::string b =
        "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n";
    const size_t header = b.size();
    auto big = [&b](const void* p) {
      const char* c = static_cast<const char*>(p);
      for (int k = 3; k >= 0; --k) b += c[k];
    };
    for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) big(&v);
    b += '\3';
    for (int32_t i : {0, 1, 3}) big(&i);
    auto e = read_mesh_file(write("bin_big.ply", b));
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.error().kind, ErrorKind::kOutOfRange);
    EXPECT_EQ(e.error().where.bit, int64_t(8 * (header + 36 + 1 + 8))) << e.error().to_string();
    EXPECT_NE(e.error().message.find("face 0 uses vertex index 3;"), std::string::npos)
        << e.error().message;
  }
  // A good ASCII PLY still loads (MeshFormatsThroughOpenMesh has one with colours).
  auto ok = read_mesh_file(ply("0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  ASSERT_TRUE(ok.ok()) << ok.error().to_string();
  EXPECT_EQ(ok->front().triangles.size(), 3u);
}

TEST_F(FaceFiles, GltfThroughAssimpWithVertexColoursAndUvs) {
  // One triangle: positions, COLOR_0, TEXCOORD_0 in one base64 buffer (3*12 + 3*16 + 3*8 bytes).
  std::vector<float> data = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 0,
                             1, 0, 1, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 1};
  std::string bytes(reinterpret_cast<const char*>(data.data()), data.size() * 4);
  static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string enc;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t n = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) n |= static_cast<uint8_t>(bytes[i + 2]);
    enc += b64[(n >> 18) & 63];
    enc += b64[(n >> 12) & 63];
    enc += i + 1 < bytes.size() ? b64[(n >> 6) & 63] : '=';
    enc += i + 2 < bytes.size() ? b64[n & 63] : '=';
  }
  const std::string gltf =
      write("t.gltf", R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
    "nodes":[{"mesh":0,"name":"tri"}],"meshes":[{"name":"tri","primitives":[{"attributes":{"POSITION":0,"COLOR_0":1,"TEXCOORD_0":2}}]}],
    "buffers":[{"byteLength":112,"uri":"data:application/octet-stream;base64,)" +
                          enc + R"("}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":48},{"buffer":0,"byteOffset":84,"byteLength":24}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5126,"count":3,"type":"VEC4"},
                 {"bufferView":2,"componentType":5126,"count":3,"type":"VEC2"}]})");
  auto m = read_mesh_file(gltf);
  ASSERT_TRUE(m.ok()) << m.error().to_string();
  ASSERT_EQ(m->size(), 1u);
  EXPECT_EQ(m->front().triangles.size(), 3u);
  ASSERT_EQ(m->front().colors.size(), 12u);
  ASSERT_EQ(m->front().uvs.size(), 6u);
}

// The mesh file, a texture and the face description are checked by one helper before a
// byte is read (base/read_file.h's regular_file_size): a regular file, at most the
// limit, and one wording for each kind ("N bytes, more than the <kind> limit of M bytes";
// the three had each their own check and words, the description's without its size).
TEST_F(FaceFiles, SizeLimitsAreOneCheckWithOneWording) {
  const std::string obj = write("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  MeshReadOptions o;
  o.max_file_bytes = 10;
  auto mesh = read_mesh_file(obj, o);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(mesh.error().to_string(),
            obj + ": 32 bytes, more than the mesh file limit of 10 bytes");
  const std::string png =
      write("red.png", std::string(reinterpret_cast<const char*>(kRedPng), sizeof kRedPng));
  auto tex = read_png_file(png, 10);
  ASSERT_FALSE(tex.ok());
  EXPECT_EQ(tex.error().to_string(), png + ": " + std::to_string(sizeof kRedPng) +
                                         " bytes, more than the texture limit of 10 bytes");
  for (const std::string& device : {std::string("/dev/zero"), dir_.string()}) {
    EXPECT_EQ(read_png_file(device).error().to_string(), device + ": not a regular file");
    EXPECT_EQ(read_mesh_file(device).error().to_string(), device + ": not a regular file");
  }
  EXPECT_EQ(read_png_file(png + ".none").error().to_string(), png + ".none: no such file");
  const std::string json = write("big.json", "");
  fs::resize_file(json, (uintmax_t{64} << 20) + 1);  // sparse: no disk used
  auto face = load_face(json);
  ASSERT_FALSE(face.ok());
  EXPECT_EQ(face.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(face.error().to_string(),
            json + ": 67108865 bytes, more than the face description limit of 67108864 bytes");
}

// An OBJ's material library is opened by OpenMesh by its name and read to its end: a FIFO
// there hung the loader (`mtllib fifo.mtl`, m4face face waited forever), a link to a
// device is not read either. Such a library is an error at its line and column; a missing
// one stays OpenMesh's warning, and a regular one is read as before. obj_named_files lists
// the libraries and the images they name, as the command's output check needs them.
TEST_F(FaceFiles, ObjMaterialLibrariesAreRegularFilesAndListed) {
  const std::string body = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  ASSERT_EQ(mkfifo((dir_ / "fifo.mtl").c_str(), 0600), 0);
  const std::string fifo = write("fifo.obj", "# a face\nmtllib  fifo.mtl \n" + body);
  auto mesh = read_mesh_file(fifo);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().kind, ErrorKind::kIo);
  EXPECT_EQ(mesh.error().to_string(), fifo + ":2:9: material library 'fifo.mtl' (" +
                                          (dir_ / "fifo.mtl").string() + "): not a regular file");
  fs::create_symlink("/dev/zero", dir_ / "zero.mtl");
  const std::string zero = write("zero.obj", "mtllib zero.mtl\n" + body);
  EXPECT_EQ(read_mesh_file(zero).error().kind, ErrorKind::kIo);
  std::vector<std::string> warnings;
  MeshReadOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  const std::string missing = write("missing.obj", "mtllib none.mtl\n" + body);
  EXPECT_TRUE(read_mesh_file(missing, o).ok());
  write("skin.mtl", "# " + std::string(120, '-') +
                        "\nnewmtl skin\nKd 1 1 1\nmap_Kd skin.png\nbump -bm 0.5 sub/bump.png\n");
  const std::string good = write("good.obj", "mtllib skin.mtl\nusemtl skin\n" + body);
  EXPECT_TRUE(read_mesh_file(good, o).ok());
  o.max_file_bytes = 100;  // the OBJ's 60 bytes pass, the library's 186 do not
  mesh = read_mesh_file(good, o);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_NE(mesh.error().to_string().find("material library 'skin.mtl'"), std::string::npos);
  const std::string folder = dir_.string() + "/";
  EXPECT_EQ(obj_named_files(good),
            (std::vector<std::string>{folder + "skin.mtl", folder + "skin.png",
                                      folder + "sub/bump.png"}));
  EXPECT_EQ(obj_named_files(fifo), std::vector<std::string>{folder + "fifo.mtl"});
  EXPECT_EQ(obj_named_files(missing), std::vector<std::string>{folder + "none.mtl"});
  EXPECT_TRUE(obj_named_files((dir_ / "fifo.mtl").string()).empty());
}

// A GLB's chunk lengths are checked against the file before Assimp allocates them; the
// error's place is the byte offset of the length (it was given as a bit offset: "byte 1
// (bit 12)" for the JSON chunk's length at byte 12).
TEST_F(FaceFiles, GlbLengthsPastTheFileAreErrorsAtTheirByte) {
  std::string glb(1024, ' ');
  auto put32 = [&](size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k) glb[at + k] = static_cast<char>(v >> (8 * k));
  };
  glb.replace(0, 4, "glTF");
  put32(4, 2);
  put32(8, 1024);
  put32(12, 0x80000000u);
  glb.replace(16, 4, "JSON");
  const std::string chunk = write("chunk.glb", glb);
  EXPECT_EQ(read_mesh_file(chunk).error().to_string(),
            chunk +
                ": byte 12 (bit 96): the JSON chunk claims 2147483648 bytes, only 1004 "
                "follow in the file");
  put32(8, 4096);
  const std::string header = write("header.glb", glb);
  EXPECT_EQ(read_mesh_file(header).error().to_string(),
            header + ": byte 8 (bit 64): the GLB header declares 4096 bytes, the file has 1024");
}

TEST_F(FaceFiles, PngTextures) {
  const std::string png(reinterpret_cast<const char*>(kRedPng), sizeof kRedPng);
  auto t = read_png_file(write("red.png", png));
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(t->width, 2);
  EXPECT_EQ(t->height, 2);
  ASSERT_EQ(t->rgba.size(), 16u);
  EXPECT_GT(t->rgba[0], 240);
  EXPECT_EQ(t->rgba[1], 0);
  EXPECT_EQ(t->rgba[3], 255);
  for (size_t cut : {size_t{0}, size_t{7}, size_t{30}, sizeof kRedPng - 5}) {
    auto bad = decode_png({kRedPng, cut}, "cut.png");
    ASSERT_FALSE(bad.ok()) << cut;
    EXPECT_EQ(bad.error().where.file, "cut.png");
  }
}

TEST_F(FaceFiles, TextureFromTheDescriptionNeedsUvs) {
  write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
  write("red.png", std::string(reinterpret_cast<const char*>(kRedPng), sizeof kRedPng));
  const std::string path = write("face.json", R"({"version":1,"unit_mm":1,
    "parts":[{"name":"skin","mesh":"tri.obj","texture":"red.png","color":[1,0.5,0.25]}]})");
  LoadOptions o;
  o.require_feature_points = false;
  auto f = load_face(path, o);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  ASSERT_EQ(f->textures.size(), 1u);
  EXPECT_EQ(f->parts[0].texture, 0);
  EXPECT_FLOAT_EQ(f->parts[0].color[1], 0.5f);
}

struct BadCase {
  const char* json;
  ErrorKind kind;
  const char* item;  // expected Location::item, "" for none
  const char* in_message;
};

TEST_F(FaceFiles, BadDescriptionsNameTheItem) {
  write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const BadCase cases[] = {
      {R"({"unit_mm":1,"parts":[]})", ErrorKind::kSyntax, "version", "missing"},
      {R"({"version":2,"unit_mm":1})", ErrorKind::kUnsupported, "version", "not supported"},
      {R"({"version":1,"parts":[{"name":"skin","mesh":"tri.obj"}]})", ErrorKind::kMissing,
       "unit_mm", "millimetres"},
      {R"({"version":1,"unit_mm":-1})", ErrorKind::kSyntax, "unit_mm", "positive"},
      {R"({"version":1,"unit_mm":1,"up":"+y","forward":"-y"})", ErrorKind::kSyntax, "forward",
       "different"},
      {R"({"version":1,"unit_mm":1,"up":"y"})", ErrorKind::kSyntax, "up", "+x"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"skin"}]})", ErrorKind::kMissing,
       "parts[0].mesh", "missing"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"skin","mesh":"tri.obj","kind":"nose"}]})",
       ErrorKind::kSyntax, "parts[0].kind", "eye_left"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"},{"name":"a","mesh":"tri.obj"}]})",
       ErrorKind::kSyntax, "parts[1].name", "twice"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj","colour":[1,1,1]}]})",
       ErrorKind::kSyntax, "parts[0].colour", "unknown key"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}],"feature_points":{"12.1":{"position":[0,0,0]}}})",
       ErrorKind::kSyntax, "feature_points.12.1", "not an MPEG-4 feature point"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}],"feature_points":{"2.1":{"part":"b","vertex":0}}})",
       ErrorKind::kSyntax, "feature_points.2.1.part", "no part is named \"b\""},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}],"feature_points":{"2.1":{"part":"a","vertex":3}}})",
       ErrorKind::kOutOfRange, "feature_points.2.1.vertex", "has 3 vertices"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}],"regions":[{"region":"nose","part":"a","vertices":[5]}]})",
       ErrorKind::kOutOfRange, "regions[0].vertices", "vertex 5"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}],"regions":[{"region":"chin","part":"a","vertices":[0]}]})",
       ErrorKind::kSyntax, "regions[0].region", "region name"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"missing.obj"}]})", ErrorKind::kIo,
       "parts[0].mesh", "no such file"},
      {R"({"version":1,"unit_mm":1,"parts":[{"name":"a","mesh":"tri.obj"}]})", ErrorKind::kMissing,
       "feature_points", "40 required feature points are missing: 2.1, 2.2,"},
      {R"([1,2])", ErrorKind::kSyntax, "", "JSON object"},
  };
  for (const BadCase& c : cases) {
    const std::string path = write("bad.json", c.json);
    auto f = load_face(path);
    ASSERT_FALSE(f.ok()) << c.json;
    EXPECT_EQ(error_kind_name(f.error().kind), std::string(error_kind_name(c.kind)))
        << c.json << "\n"
        << f.error().to_string();
    EXPECT_EQ(f.error().where.item, c.item) << c.json;
    EXPECT_NE(f.error().message.find(c.in_message), std::string::npos) << c.json << "\n"
                                                                       << f.error().to_string();
    EXPECT_EQ(f.error().where.file, path) << c.json;
  }
}

TEST_F(FaceFiles, JsonSyntaxErrorsHaveLineAndColumn) {
  const std::string path = write("bad.json", "{\n  \"version\": 1,\n  \"unit_mm\": ,\n}");
  auto f = load_face(path);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().kind, ErrorKind::kSyntax);
  EXPECT_EQ(f.error().where.line, 3);
  EXPECT_EQ(f.error().where.column, 14);
  auto deep = parse_face_description(std::string(1000, '[') + std::string(1000, ']'), "deep.json");
  ASSERT_FALSE(deep.ok());
  EXPECT_EQ(deep.error().kind, ErrorKind::kLimitExceeded);
}

TEST_F(FaceFiles, BadMeshes) {
  const std::string nonmanifold = write("nm.obj",
                                        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
                                        "f 1 2 3\nf 2 1 4\nf 1 2 5\n");
  const std::string empty = write("empty.obj", "# nothing\n");
  const std::string junk = write("junk.ply", "this is not a ply file\n");
  const std::string nan = write("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string unknown = write("x.xyz", "1 2 3\n");
  // OpenMesh 9.0 loops forever on an OFF file that ends after its keyword (fuzz_mesh_loader).
  const std::string off_only = write("only.off", "OFF\n");
  const std::string off_junk = write("junk.off", "OFF\nthree four\n");
  const std::string off_huge = write("huge.off", "OFF 2000000000 1 0\n");
  for (const auto& [path, kind] : {std::pair{nonmanifold, ErrorKind::kInvalid},
                                   {empty, ErrorKind::kInvalid},
                                   {junk, ErrorKind::kSyntax},
                                   {nan, ErrorKind::kInvalid},
                                   {off_only, ErrorKind::kSyntax},
                                   {off_junk, ErrorKind::kSyntax},
                                   {off_huge, ErrorKind::kLimitExceeded},
                                   {unknown, ErrorKind::kUnsupported},
                                   {(dir_ / "none.obj").string(), ErrorKind::kIo}}) {
    auto m = read_mesh_file(path);
    ASSERT_FALSE(m.ok()) << path;
    EXPECT_EQ(error_kind_name(m.error().kind), std::string(error_kind_name(kind)))
        << path << ": " << m.error().to_string();
    EXPECT_EQ(m.error().where.file, path);
  }
}

TEST_F(FaceFiles, BareMeshNeedsLenientLoading) {
  const std::string obj = write("q.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  auto strict = load_face(obj);
  ASSERT_FALSE(strict.ok());
  EXPECT_EQ(strict.error().kind, ErrorKind::kMissing);
  LoadOptions o;
  o.require_feature_points = false;
  auto lenient = load_face(obj, o);
  ASSERT_TRUE(lenient.ok()) << lenient.error().to_string();
  EXPECT_EQ(lenient->parts.size(), 1u);
  EXPECT_EQ(lenient->parts[0].kind, PartKind::kSkin);
  for (Region r : lenient->vertex_region) EXPECT_EQ(r, Region::kRemainder);
}

// OpenMesh's own messages reach the user as one line in the project's words, with the
// file's name: its PLY reader wrote "1The reader encountered invalid faces, that could not
// be added." (a count glued to the sentence), its OFF reader one "ImporterT: Face has equal
// vertices" line per face, which came out as one warning of several lines.
TEST_F(FaceFiles, OpenMeshMessagesAreOneCleanLine) {
  const std::string ply =
      write("deg.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nelement face 3\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n3 1 1 2\n");
  const std::string off = write("deg.off",
                                "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n"
                                "3 1 1 2\n3 3 2 3\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {ply, ply + ": the mesh reader left out 1 face it could not add (a face that names a "
                  "vertex twice, or one its surface cannot take)"},
      {off, off + ": the mesh reader left out 2 faces that name a vertex twice"},
  };
  for (const auto& [path, want] : cases) {
    std::vector<std::string> warnings;
    MeshReadOptions o;
    o.warn = [&](const std::string& w) { warnings.push_back(w); };
    auto m = read_mesh_file(path, o);
    ASSERT_TRUE(m.ok()) << m.error().to_string();
    EXPECT_EQ(m->front().triangles.size(), 6u) << path;
    ASSERT_EQ(warnings.size(), 1u) << path;
    EXPECT_EQ(warnings[0], want);
  }
}

// An OBJ face that names a vertex twice was dropped (fewer than 3 vertices left) or read
// without the repeat by OpenMesh without a word: it is a warning naming the first such
// face's line and column and the count (not an error: it names only vertices that exist,
// so nothing shifts, and exporters write collapsed quads). Every other face is read.
TEST_F(FaceFiles, ObjFaceNamingAVertexTwiceIsAWarningWithItsLine) {
  const std::string tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
  struct Case {
    std::string name, faces, want;
    size_t triangles;
  };
  const std::vector<Case> cases = {
      {"drop.obj", "f 2 2 3\n",
       ":7:5: a face names vertex 2 twice: fewer than 3 vertices "
       "remain, the face is left out",
       2},
      {"drops.obj", "f 2 4 -3\nf 4 4 4\nf 1 4 2\n",
       ":7:7: a face names vertex 2 twice: fewer than 3 vertices remain, the face is left out "
       "(2 such faces, the last at line 8)",
       3},
      {"quad.obj", "f 2 4 3 3\n",
       ":7:9: a face names vertex 3 twice: the face is read without the repeat", 3},
  };
  for (const Case& c : cases) {
    const std::string path = write(c.name, tetra + c.faces);
    std::vector<std::string> warnings;
    MeshReadOptions o;
    o.warn = [&](const std::string& w) { warnings.push_back(w); };
    auto m = read_mesh_file(path, o);
    ASSERT_TRUE(m.ok()) << m.error().to_string();
    EXPECT_EQ(m->front().triangles.size(), 3 * c.triangles) << c.name;
    ASSERT_EQ(warnings.size(), 1u) << c.name;
    EXPECT_EQ(warnings[0], path + c.want);
  }
  std::vector<std::string> none;
  MeshReadOptions o;
  o.warn = [&](const std::string& w) { none.push_back(w); };
  ASSERT_TRUE(read_mesh_file(write("fine.obj", tetra + "f 2 4 3\n"), o).ok());
  EXPECT_TRUE(none.empty());
}

TEST_F(FaceFiles, DegenerateTrianglesAreDroppedWithAWarning) {
  MeshData m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.triangles = {0, 1, 2, 0, 0, 1};
  FaceDescription d;
  d.unit_mm = 1;
  d.parts.push_back({"skin", PartKind::kSkin, "m.obj", {}, {}, std::nullopt});
  std::vector<std::string> warnings;
  AssembleOptions o;
  o.require_feature_points = false;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  std::vector<MeshData> meshes{m};
  auto f = assemble_face(d, meshes, "d.json", o);
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  EXPECT_EQ(f->triangle_count(), 1u);
  ASSERT_FALSE(warnings.empty());
  m.triangles = {0, 1, 7};
  meshes = {m};
  auto bad = assemble_face(d, meshes, "d.json", o);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, ErrorKind::kOutOfRange);
}

TEST(DefaultFacePath, NamesAFaceJson) {
  EXPECT_NE(default_face_path().find("face.json"), std::string::npos);
}

}  // namespace
}  // namespace m4face::face
