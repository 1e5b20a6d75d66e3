#include "m4face/drive/obj_export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "m4face/face/procedural_head.h"

namespace m4face::drive {
namespace {

namespace fs = std::filesystem;

struct Obj {
  std::vector<std::string> objects;
  std::vector<std::array<double, 3>> v;
  size_t faces = 0;
  uint32_t max_index = 0;
};

Obj read_obj(const std::string& path) {
  Obj o;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "o") {
      std::string name;
      s >> name;
      o.objects.push_back(name);
    } else if (tag == "v") {
      std::array<double, 3> p;
      s >> p[0] >> p[1] >> p[2];
      o.v.push_back(p);
    } else if (tag == "f") {
      ++o.faces;
      std::string tok;
      while (s >> tok) o.max_index = std::max(o.max_index, static_cast<uint32_t>(std::stoul(tok)));
    }
  }
  return o;
}

TEST(ObjExport, WritesEveryPartInFaceOrder) {
  face::FaceModel f = face::make_procedural_head();
  std::vector<float> pos = f.positions;
  pos[5 * 3 + 1] += 1.5f;
  const std::string path = std::string(M4FACE_BINARY_DIR) + "/test_drive_export.obj";
  Status st = write_obj(f, pos, f.normals, path);
  ASSERT_TRUE(st.ok()) << st.error().to_string();
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  Obj o = read_obj(path);
  ASSERT_EQ(o.objects.size(), f.parts.size());
  for (size_t i = 0; i < f.parts.size(); ++i) EXPECT_EQ(o.objects[i], f.parts[i].name);
  ASSERT_EQ(o.v.size(), f.vertex_count());
  for (size_t i = 0; i < o.v.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(o.v[i][k], pos[i * 3 + k], 1e-5);
  EXPECT_EQ(o.faces, f.triangle_count());
  EXPECT_LE(o.max_index, f.vertex_count());
}

TEST(ObjExport, FailureLeavesNoFile) {
  face::FaceModel f = face::make_procedural_head();
  const std::string path = std::string(M4FACE_BINARY_DIR) + "/no_such_dir/x.obj";
  Status st = write_obj(f, {}, {}, path);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::kIo);
  EXPECT_FALSE(fs::exists(path));
  std::vector<float> wrong(3);
  Status bad = write_obj(f, wrong, {}, std::string(M4FACE_BINARY_DIR) + "/x.obj");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, ErrorKind::kUsage);
}

}  // namespace
}  // namespace m4face::drive
