// `m4face render`, `export` and `face` tried as a hostile user would: inputs read once,
// unbounded files, silently wrong meshes, outputs that are inputs or stdout, signals and
// failures in the middle of a run, concurrent runs, option values at and past the edges.
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdint>
#include <thread>

#include "cli_player_util.h"

extern char** environ;

namespace m4face::cli_player_test {
namespace {

namespace fs = std::filesystem;

class CliHostilePlayer : public CliPlayerTest {
 protected:
  std::string file(const std::string& name, const std::string& bytes) {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  // A FIFO fed with the bytes of `source` by a background writer (gives up after 60 s).
  std::string fifo(const std::string& name, const std::string& source) {
    EXPECT_EQ(mkfifo(path(name).c_str(), 0600), 0);
    EXPECT_EQ(std::system(
                  ("(timeout 60 cat " + quote(source) + " >" + quote(path(name)) + " &)").c_str()),
              0);
    return path(name);
  }
  // Starts `m4face <args>` (already quoted) in the background; stderr to `err`.
  pid_t spawn(const std::string& args, const std::string& err) {
    const std::string cmd =
        "ulimit -c 0; exec " + quote(M4FACE_CLI_PATH) + " " + args + " 2>" + quote(err);
    const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
    pid_t pid = 0;
    EXPECT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
    return pid;
  }
  // `m4face <args>` with stdout going to `out` (a device such as /dev/full), stderr captured.
  Ran run_to(const std::string& args, const std::string& out) {
    const std::string err = path("stderr.txt");
    const int status = std::system(
        ("timeout 60 " + quote(M4FACE_CLI_PATH) + " " + args + " >" + out + " 2>" + quote(err))
            .c_str());
    Ran r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = slurp(err);
    fs::remove(err);
    return r;
  }
  static int wait_status(pid_t pid) {
    int status = 0;
    EXPECT_EQ(waitpid(pid, &status, 0), pid);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  // Files anywhere under the test folder whose name contains `part`.
  std::vector<std::string> find(const std::string& part) const {
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      if (e.path().filename().string().find(part) != std::string::npos)
        found.push_back(e.path().string());
    return found;
  }
};

// A closed mesh (an octahedron) as OBJ lines; `extra` goes after the vertices.
std::string octahedron(const std::string& extra = "") {
  return "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n" + extra +
         "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
}

// A face file with one part whose texture is `texture`.
std::string face_with_texture(const std::string& texture) {
  return R"({"version": 1, "unit_mm": 1, "parts": [{"name": "skin", "mesh": "head.obj", "texture": ")" +
         texture + R"("}], "feature_points": {}})";
}

// A .wav of `seconds` of silence, 8 kHz mono 16-bit.
void write_wav(const std::string& p, double seconds) {
  const uint32_t samples = static_cast<uint32_t>(seconds * 8000), bytes = samples * 2;
  std::ofstream f(p, std::ios::binary);
  auto u32 = [&](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
  auto u16 = [&](uint16_t v) { f.write(reinterpret_cast<const char*>(&v), 2); };
  f << "RIFF";
  u32(36 + bytes);
  f << "WAVEfmt ";
  u32(16);
  u16(1);
  u16(1);
  u32(8000);
  u32(16000);
  u16(2);
  u16(16);
  f << "data";
  u32(bytes);
  const std::string zeros(bytes, '\0');
  f.write(zeros.data(), static_cast<std::streamsize>(bytes));
}

TEST_F(CliHostilePlayer, FifoInputsAreReadOnce) {
  write_synthetic_fap(path("talk.fap"), 6);
  ASSERT_EQ(run("encode " + quote(path("talk.fap")) + " -o " + quote(path("talk.fba"))).code, 0);
  Ran r = run("render " + quote(fifo("a.fifo", path("talk.fap"))) + " --size 64x48 --quiet -o " +
                  quote(path("a.mp4")),
              "", "timeout 60");
  EXPECT_EQ(r.code, 0) << r.err;  // 124 before: the FIFO was opened a second time
  EXPECT_TRUE(fs::exists(path("a.mp4")));
  r = run("render " + quote(fifo("b.fifo", path("talk.fba"))) + " --size 64x48 --quiet -o " +
              quote(path("b.mp4")),
          "", "timeout 60");
  EXPECT_EQ(r.code, 0) << r.err;
  r = run("export " + quote(fifo("c.fifo", path("talk.fba"))) + " --frame 3 -o " +
              quote(path("pose.obj")),
          "", "timeout 60");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(path("pose.obj")));
}

// Every reader checks the size (and that it reads a regular file) before reading.
TEST_F(CliHostilePlayer, SizeLimitsAreCheckedBeforeReading) {
  file("head.obj", octahedron());
  // "timeout" and a 1.5 GB address space: reading the file would fail, not pass slowly.
  const std::string limit = memory_limit(1500000) + " timeout 30";
  Ran r = run("face --face " + quote(file("zero.json", face_with_texture("/dev/zero"))), "", limit);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("/dev/zero: not a regular file"), std::string::npos) << r.err;

  fs::resize_file(file("big.png", ""), uintmax_t{3} << 30);  // sparse: no disk used
  r = run("face --face " + quote(file("big.json", face_with_texture("big.png"))), "", limit);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("more than the texture limit"), std::string::npos) << r.err;

  // A 160 KB GLB whose JSON chunk claims 2^31 bytes.
  std::string glb(160 * 1024, ' ');
  auto put32 = [&](size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k) glb[at + k] = static_cast<char>(v >> (8 * k));
  };
  glb.replace(0, 4, "glTF");
  put32(4, 2);
  put32(8, static_cast<uint32_t>(glb.size()));
  put32(12, 0x80000000u);
  glb.replace(16, 4, "JSON");
  r = run("face --face " + quote(file("huge.glb", glb)), "", limit);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("the JSON chunk claims 2147483648 bytes"), std::string::npos) << r.err;

  write_synthetic_fap(path("talk.fap"), 3);
  r = run("export " + quote(path("talk.fap")) + " --visemes /dev/zero --frame 0 -o " +
              quote(path("p.obj")),
          "", limit);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("/dev/zero: not a regular file"), std::string::npos) << r.err;
  fs::resize_file(file("big.json", ""), uintmax_t{3} << 30);
  r = run("export " + quote(path("talk.fap")) + " --visemes " + quote(path("big.json")) +
              " --frame 0 -o " + quote(path("p.obj")),
          "", limit);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("more than the viseme and expression file limit"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(path("p.obj")));
}

// The side files that were still read whole: a --background picture (a FIFO or /dev/zero
// ended in "internal error: std::bad_alloc"), a convert --mapping file and a capture. Each
// is checked before reading: a FIFO that no writer ever opens (a read would block until
// the timeout) is "not a regular file", and a sparse 3 GB file is past the limit.
TEST_F(CliHostilePlayer, SideFilesAreCheckedBeforeReading) {
  const std::string limit = memory_limit(1500000) + " timeout 60";
  const std::string fifo = path("side.fifo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  write_synthetic_fap(path("talk.fap"), 3);
  const std::string big_png = file("big.png", ""), big_json = file("big.json", "");
  const std::string big_csv = file("big.csv", "");
  for (const std::string& big : {big_png, big_json, big_csv})
    fs::resize_file(big, uintmax_t{3} << 30);  // sparse: no disk used
  struct Case {
    std::string args, message;
  };
  const std::string render = "render " + quote(path("talk.fap")) + " --size 64x48 --quiet -o " +
                             quote(path("x.mp4")) + " --background ";
  const std::string convert =
      "convert " + quote(path("talk.fap")) + " -o " + quote(path("x.csv")) + " --mapping ";
  const std::vector<Case> cases = {
      {render + quote(fifo), fifo + ": not a regular file"},
      {render + quote(big_png),
       big_png + ": 3221225472 bytes, more than the --background picture limit"},
      {convert + quote(fifo), fifo + ": not a regular file"},
      {convert + quote(big_json),
       big_json + ": 3221225472 bytes, more than the --mapping file limit"},
      {"convert " + quote(big_csv) + " -o " + quote(path("x.fap")),
       big_csv + ": 3221225472 bytes, more than the capture limit"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    Ran r = run(c.args, "", limit);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(path("x.mp4")));
  EXPECT_FALSE(fs::exists(path("x.csv")));
  EXPECT_FALSE(fs::exists(path("x.fap")));
}

// Non-finite OBJ coordinates and face indices that name no vertex are errors with the
// file, line and column (OpenMesh would skip the line, shifting every later vertex, or
// drop the face).
TEST_F(CliHostilePlayer, BadObjVerticesAndIndicesAreErrors) {
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases = {
      {octahedron("v nan nan nan\n"), "bad.obj:7:3: vertex coordinate 'nan' is not finite"},
      {octahedron("v 0 inf 0\n"), "bad.obj:7:5: vertex coordinate 'inf' is not finite"},
      {octahedron("v 0 0 -1e999\n"), "bad.obj:7:7: vertex coordinate '-1e999' is not finite"},
      {octahedron("f 0 1 2\n"), "bad.obj:7:3: vertex index 0: OBJ indices start at 1"},
      {octahedron("f 1 2 999999\n"),
       "bad.obj:7:7: vertex index 999999 is past the last vertex (the file has 6)"},
      {octahedron("f 1 -999999 2\n"),
       "bad.obj:7:5: vertex index -999999 reaches before the first vertex"},
      {octahedron("f 1/9 2/1 3/1\n"), "bad.obj:7:5: texture coordinate index 9 is past the last"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    Ran r = run("face --face " + quote(file("bad.obj", c.text)));
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  Ran r = run("face --face " + quote(file("good.obj", octahedron("vt 0 0\n"))));
  EXPECT_EQ(r.code, 0) << r.err;
}

// A glTF triangle index past the vertices is an error, not a dropped triangle.
TEST_F(CliHostilePlayer, BadGltfIndicesAreErrors) {
  // 3 vertices (36 bytes of floats), then 2 triangles of uint16 indices; the second uses 7.
  std::string bin;
  auto f32 = [&](float v) { bin.append(reinterpret_cast<const char*>(&v), 4); };
  auto u16 = [&](uint16_t v) { bin.append(reinterpret_cast<const char*>(&v), 2); };
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) f32(v);
  for (uint16_t i : {0, 1, 2, 0, 2, 7}) u16(i);
  std::ofstream(path("mesh.bin"), std::ios::binary) << bin;
  const std::string gltf =
      R"({"asset": {"version": "2.0"}, "buffers": [{"uri": "mesh.bin", "byteLength": 48}],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
               {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
 "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";
  Ran r = run("face --face " + quote(file("bad.gltf", gltf)));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bad.gltf"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("index"), std::string::npos) << r.err;
}

TEST_F(CliHostilePlayer, OutputThatIsAnInputIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  const std::string before = slurp(path("in.fap"));
  file("head.obj", octahedron());
  const std::string fap = quote(path("in.fap"));
  for (const std::string& args :
       {"render " + fap + " --size 64x48 -o " + fap, "export " + fap + " --frame 0 -o " + fap,
        "export " + fap + " --face " + quote(path("head.obj")) + " --frame 0 -o " +
            quote(path("head.obj"))}) {
    SCOPED_TRACE(args);
    Ran r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(path("in.fap")), before);
  EXPECT_EQ(slurp(path("head.obj")), octahedron());
}

// The files a face description names are inputs too: `face --png` onto the face's
// texture replaced it with the drawing (exit 0), and export -o onto a part's mesh
// replaced the mesh with the export. Refused before the face is read, as a usage error.
TEST_F(CliHostilePlayer, OutputThatIsAFileOfTheFaceIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  file("head.obj", octahedron());
  ASSERT_EQ(run("face --face " + quote(path("head.obj")) + " --size 64x48 --png " +
                quote(path("skin.png")))
                .code,
            0);
  const std::string png = slurp(path("skin.png"));
  const std::string desc = file("face.json", face_with_texture("skin.png"));
  const std::string face = " --face " + quote(desc);
  const std::string fap = quote(path("in.fap"));
  for (const std::string& args :
       {"face" + face + " --size 64x48 --png " + quote(path("skin.png")),
        "face" + face + " --size 64x48 --png " + quote(desc),
        "muscles" + face + " --png " + quote(path("head.obj")),
        "export " + fap + face + " --frame 0 -o " + quote(path("head.obj")),
        "export " + fap + face + " --frame 0 -o " + quote(path("skin.png")),
        "render " + fap + face + " --size 64x48 -o " + quote(path("skin.png"))}) {
    SCOPED_TRACE(args);
    Ran r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(path("skin.png")), png);
  EXPECT_EQ(slurp(path("head.obj")), octahedron());
  EXPECT_EQ(slurp(desc), face_with_texture("skin.png"));
}

// An OBJ face's material library and the images it names are files of the face too:
// export -o onto the library replaced the file OpenMesh had just read, and face --png onto
// the image its map_Kd names replaced the image, both exit 0. Refused as the face's other
// files are, for a face given as an OBJ and for an OBJ part of a description.
TEST_F(CliHostilePlayer, OutputThatIsAnObjFacesMaterialFileIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  const std::string mtl = "newmtl skin\nKd 0.8 0.6 0.5\nmap_Kd maps/skin_colour.png\n";
  file("head.mtl", mtl);
  fs::create_directories(path("maps"));
  file("maps/skin_colour.png", "an image the face names");
  const std::string obj_text = "mtllib head.mtl\n" + octahedron("usemtl skin\n");
  const std::string obj = quote(file("head.obj", obj_text));
  const std::string desc = quote(file("face.json", face_with_texture("skin.png")));
  const std::string fap = quote(path("in.fap"));
  const std::string library = quote(path("head.mtl"));
  const std::string image = quote(path("maps/skin_colour.png"));
  for (const std::string& args : {"export " + fap + " --face " + obj + " --frame 0 -o " + library,
                                  "face --face " + obj + " --size 64x48 --png " + image,
                                  "export " + fap + " --face " + desc + " --frame 0 -o " + library,
                                  "muscles --face " + desc + " --png " + image}) {
    SCOPED_TRACE(args);
    Ran r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(path("head.mtl")), mtl);
  EXPECT_EQ(slurp(path("maps/skin_colour.png")), "an image the face names");
  EXPECT_EQ(slurp(path("head.obj")), obj_text);
}

// A glTF face's external buffers and images are files of the face too (Assimp reads them):
// an output naming one is refused, whether the face is the .gltf or a description naming it.
TEST_F(CliHostilePlayer, OutputThatIsAGltfFacesBufferOrImageIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  fs::create_directories(path("maps"));
  file("head data.bin", "the face's buffer");
  file("maps/skin.png", "an image the face names");
  const std::string gltf_text =
      R"({"asset":{"version":"2.0"},"buffers":[{"uri":"head%20data.bin","byteLength":17},)"
      R"({"uri":"data:application/octet-stream;base64,AAAA","byteLength":3}],)"
      R"("images":[{"uri":"maps/skin.png"}]})";
  const std::string gltf = quote(file("head.gltf", gltf_text));
  const std::string desc = quote(file(
      "face.json",
      R"({"version": 1, "unit_mm": 1, "parts": [{"name": "skin", "mesh": "head.gltf"}], "feature_points": {}})"));
  const std::string fap = quote(path("in.fap"));
  const std::string buffer = quote(path("head data.bin"));
  const std::string image = quote(path("maps/skin.png"));
  for (const std::string& args : {"export " + fap + " --face " + gltf + " --frame 0 -o " + buffer,
                                  "face --face " + gltf + " --size 64x48 --png " + image,
                                  "muscles --face " + desc + " --png " + image}) {
    SCOPED_TRACE(args);
    Ran r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(path("head data.bin")), "the face's buffer");
  EXPECT_EQ(slurp(path("maps/skin.png")), "an image the face names");
}

// The same for a face Assimp reads (here COLLADA): the images its materials name are files
// of the face, whatever their kind (a diffuse map the loader reads, a normal map it does not).
TEST_F(CliHostilePlayer, OutputThatIsAColladaFacesImageIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  fs::create_directories(path("maps"));
  file("maps/skin.png", "the diffuse map");
  file("maps/bump.png", "the normal map");
  const std::string image = [](const std::string& id, const std::string& file) {
    return "<image id=\"" + id + "\"><init_from>" + file + "</init_from></image>";
  }("skin", "maps/skin.png");
  const std::string dae = quote(file(
      "head.dae",
      R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <library_images>)" +
          image + R"(<image id="bump"><init_from>maps/bump.png</init_from></image></library_images>
 <library_effects><effect id="fx"><profile_COMMON>
  <newparam sid="s-surf"><surface type="2D"><init_from>skin</init_from></surface></newparam>
  <newparam sid="s-samp"><sampler2D><source>s-surf</source></sampler2D></newparam>
  <newparam sid="b-surf"><surface type="2D"><init_from>bump</init_from></surface></newparam>
  <newparam sid="b-samp"><sampler2D><source>b-surf</source></sampler2D></newparam>
  <technique sid="common"><phong><diffuse><texture texture="s-samp" texcoord="uv"/></diffuse>
  </phong><extra><technique profile="FCOLLADA"><bump><texture texture="b-samp" texcoord="uv"/></bump>
  </technique></extra></technique></profile_COMMON></effect></library_effects>
 <library_materials><material id="mat"><instance_effect url="#fx"/></material></library_materials>
 <library_geometries><geometry id="g"><mesh>
  <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
   <technique_common><accessor source="#pa" count="3" stride="3"><param name="X" type="float"/>
   <param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
  <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
  <triangles material="m" count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g">
  <bind_material><technique_common><instance_material symbol="m" target="#mat"/></technique_common>
  </bind_material></instance_geometry></node></visual_scene></library_visual_scenes>
 <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)"));
  const std::string fap = quote(path("in.fap"));
  for (const char* name : {"maps/skin.png", "maps/bump.png"}) {
    for (const std::string& args : {"export " + fap + " --face " + dae + " --frame 0 -o ",
                                    "face --face " + dae + " --size 64x48 --png "}) {
      SCOPED_TRACE(args + name);
      Ran r = run(args + quote(path(name)));
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
    }
  }
  EXPECT_EQ(slurp(path("maps/skin.png")), "the diffuse map");
  EXPECT_EQ(slurp(path("maps/bump.png")), "the normal map");
}

// -o - : OBJ streams to stdout; an MP4 or a folder cannot, and says so.
TEST_F(CliHostilePlayer, DashOutputIsStdoutOrARefusal) {
  write_synthetic_fap(path("in.fap"), 3);
  const std::string fap = quote(path("in.fap"));
  Ran r = run("export " + fap + " --frame 1 -o -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("# m4face deformed face", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("\nf "), std::string::npos);
  r = run("render " + fap + " --size 64x48 -o -");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot be written to stdout"), std::string::npos) << r.err;
  r = run("export " + fap + " --all -o -");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot go to stdout"), std::string::npos) << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"in.fap"});
}

// An MP4 needs a regular file (its index goes at the front once every frame is known): a
// device is refused up front as a usage error, and the device stays a device.
TEST_F(CliHostilePlayer, RenderToADeviceIsRefused) {
  write_synthetic_fap(path("in.fap"), 3);
  Ran r = run("render " + quote(path("in.fap")) + " --size 64x48 -o /dev/null");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/null: is not a regular file; an MP4 is written to a regular file"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_EQ(entries(), std::vector<std::string>{"in.fap"});
}

// An OBJ on stdout that cannot be written (/dev/full) is a failure, said once.
TEST_F(CliHostilePlayer, ExportToAFullStdoutFails) {
  write_synthetic_fap(path("in.fap"), 3);
  Ran r = run_to("export " + quote(path("in.fap")) + " --frame 2 -o -", "/dev/full");
  EXPECT_EQ(r.code, 1) << r.err;
  size_t said = 0;
  for (size_t at = r.err.find("No space left on device"); at != std::string::npos;
       at = r.err.find("No space left on device", at + 1))
    ++said;
  EXPECT_EQ(said, 1u) << r.err;  // twice before: export's own error, then main's check
  EXPECT_NE(r.err.find("cannot write to stdout: No space left on device"), std::string::npos)
      << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"in.fap"});
}

// A full disk during export --all: the write error is reported and nothing is left, neither
// the new folder nor the staging folder nor a partial frame. A full disk is made portably,
// without root or a small file system, by a file size limit (RLIMIT_FSIZE, 32 KB; each OBJ
// of the default head is about 1 MB) with SIGXFSZ ignored, so that write() fails with EFBIG
// as it fails with ENOSPC on a full disk.
TEST_F(CliHostilePlayer, ExportAllOnAFullDiskLeavesNothing) {
  write_synthetic_fap(path("in.fap"), 4);
  const std::string full_disk = "trap '' XFSZ; ulimit -f 64; timeout 60";
  Ran r =
      run("export " + quote(path("in.fap")) + " --all -o " + quote(path("frames")), "", full_disk);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("write error: File too large"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("frames")));
  EXPECT_TRUE(find(".export-").empty());
  EXPECT_TRUE(find(".obj").empty());
  // An existing folder keeps what it held, and only that.
  fs::create_directories(path("frames"));
  file("frames/keep.txt", "mine");
  r = run("export " + quote(path("in.fap")) + " --all -o " + quote(path("frames")), "", full_disk);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_EQ(entries("frames"), std::vector<std::string>{"keep.txt"});
  EXPECT_TRUE(find(".export-").empty());
  // The same export without the limit writes every frame: the limit was the only failure.
  r = run("export " + quote(path("in.fap")) + " --all -o " + quote(path("frames")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(entries("frames").size(), 5u);
}

// SIGHUP, SIGQUIT and SIGTERM in the middle of a render leave nothing: no MP4, no
// temporary file, no PNG frame and not the PNG folder it created.
TEST_F(CliHostilePlayer, SignalsDuringRenderLeaveNothing) {
  write_synthetic_fap(path("long.fap"), 5000);
  for (int sig : {SIGHUP, SIGQUIT, SIGTERM}) {
    SCOPED_TRACE(sig);
    fs::create_directories(path("out"));
    const pid_t pid =
        spawn("render " + quote(path("long.fap")) + " --size 64x48 --quiet --png-dir " +
                  quote(path("out/png")) + " -o " + quote(path("out/long.mp4")),
              path("err.txt"));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline &&
           !(fs::exists(path("out/png")) && entries("out/png").size() >= 5))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_EQ(kill(pid, sig), 0);
    EXPECT_EQ(wait_status(pid), 1);
    EXPECT_NE(slurp(path("err.txt")).find("interrupted by SIG"), std::string::npos)
        << slurp(path("err.txt"));
    EXPECT_TRUE(entries("out").empty()) << entries("out").size();
    fs::remove_all(path("out"));
  }
}

// export --all: a failure (a bad frame) or a signal leaves the output folder as it was.
TEST_F(CliHostilePlayer, ExportAllLeavesNothingBehind) {
  write_synthetic_fap(path("good.fap"), 4);
  std::string bad = slurp(path("good.fap")) + "0 0 1 zz\n";  // a fifth "mask line" that is not one
  file("bad.fap", bad);
  Ran r = run("export " + quote(path("bad.fap")) + " --all -o " + quote(path("frames")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bad.fap:10"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("frames")));
  EXPECT_TRUE(find(".export-").empty());
  // An existing folder keeps what it held.
  fs::create_directories(path("frames"));
  file("frames/keep.txt", "mine");
  r = run("export " + quote(path("bad.fap")) + " --all -o " + quote(path("frames")));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(entries("frames"), std::vector<std::string>{"keep.txt"});
  r = run("export " + quote(path("good.fap")) + " --all -o " + quote(path("frames")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(entries("frames"),
            (std::vector<std::string>{"frame_000000.obj", "frame_000001.obj", "frame_000002.obj",
                                      "frame_000003.obj", "keep.txt"}));
  // Interrupted.
  write_synthetic_fap(path("long.fap"), 3000);
  const pid_t pid = spawn("export " + quote(path("long.fap")) + " --all -o " + quote(path("many")),
                          path("err.txt"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && find("frame_0000").size() < 4 + 3)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_status(pid), 1);
  EXPECT_NE(slurp(path("err.txt")).find("interrupted by SIGTERM"), std::string::npos)
      << slurp(path("err.txt"));
  EXPECT_FALSE(fs::exists(path("many")));
  EXPECT_TRUE(find(".export-").empty());
}

// Concurrent exports to one path: each writes its own temporary file, all succeed, and
// the file is whole.
TEST_F(CliHostilePlayer, ConcurrentExportsDoNotMix) {
  write_synthetic_fap(path("in.fap"), 3);
  ASSERT_EQ(run("export " + quote(path("in.fap")) + " --frame 2 -o " + quote(path("ref.obj"))).code,
            0);
  std::vector<pid_t> pids;
  for (int i = 0; i < 4; ++i)
    pids.push_back(
        spawn("export " + quote(path("in.fap")) + " --frame 2 -o " + quote(path("pose.obj")),
              path("err" + std::to_string(i) + ".txt")));
  for (size_t i = 0; i < pids.size(); ++i)
    EXPECT_EQ(wait_status(pids[i]), 0) << slurp(path("err" + std::to_string(i) + ".txt"));
  EXPECT_EQ(slurp(path("pose.obj")), slurp(path("ref.obj")));
  EXPECT_TRUE(find(".tmp").empty());
}

// Option values that were unclear or unchecked are usage errors (2) up front.
TEST_F(CliHostilePlayer, OptionValuesAreChecked) {
  write_synthetic_fap(path("in.fap"), 3);
  fs::create_directories(path("dir"));
  const std::string fap = quote(path("in.fap"));
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"export " + fap + " --frame 1 -o " + quote(path("dir")),
       "with --frame, -o names the OBJ file"},
      {"export " + fap + " --frame -1 -o " + quote(path("p.obj")), "--frame must be"},
      {"export " + fap + " --all --fps 1e9 -o " + quote(path("frames")), "up to 240"},
      {"export " + fap + " --all --fps 0 -o " + quote(path("frames")), "--fps must be"},
      {"export " + fap + " --frame 1 -o ''", "empty"},
      {"render " + fap + " -o ''", "empty"},
      {"render " + fap + " --fps 0 -o " + quote(path("o.mp4")), "--fps must be"},
      {"render " + fap + " --fps 1000 -o " + quote(path("o.mp4")), "up to 240"},
      {"render " + fap + " --samples 0 -o " + quote(path("o.mp4")),
       "--samples must be 1, 2, 4 or 8"},
      {"render " + fap + " --samples -1 -o " + quote(path("o.mp4")), "--samples"},
      {"render " + fap + " --samples 3 -o " + quote(path("o.mp4")), "--samples"},
      {"render " + fap + " --samples 16 -o " + quote(path("o.mp4")), "--samples"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    Ran r = run(c.args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  EXPECT_EQ(entries(), (std::vector<std::string>{"dir", "in.fap"}));
  Ran help = run("export --help");
  EXPECT_NE(help.out.find("up to 240"), std::string::npos) << help.out;
}

// JSON errors say where: line and column, also for a number out of range.
TEST_F(CliHostilePlayer, JsonErrorsHaveLineAndColumn) {
  write_synthetic_fap(path("in.fap"), 3);
  const std::string fap = quote(path("in.fap"));
  file("bad.json", "{\"visemes\": {\n  \"aa\": {\"open_jaw\": 7,,}}}\n");
  Ran r = run("export " + fap + " --visemes " + quote(path("bad.json")) + " --frame 0 -o " +
              quote(path("p.obj")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bad.json:2:"), std::string::npos) << r.err;
  file("big.json", "{\"visemes\": {\n  \"aa\": {\"open_jaw\": 1e400}}}\n");
  r = run("export " + fap + " --visemes " + quote(path("big.json")) + " --frame 0 -o " +
          quote(path("p.obj")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("big.json:2:"), std::string::npos) << r.err;
  file("head.obj", octahedron());
  file("face.json",
       "{\"version\": 1, \"unit_mm\": 1,\n \"parts\": [{\"name\": \"skin\", \"mesh\": "
       "\"head.obj\"}],\n"
       " \"feature_points\": {\"2.1\": {\"position\": [0, 1e400, 0]}}}\n");
  r = run("face --face " + quote(path("face.json")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("face.json:3:"), std::string::npos) << r.err;
}

// --audio-tail hold with audio much longer than the stream warns before the work, and
// --help says what hold costs.
TEST_F(CliHostilePlayer, HoldingForLongAudioWarnsUpFront) {
  write_synthetic_fap(path("in.fap"), 4);
  write_wav(path("long.wav"), 12);
  Ran r = run("render " + quote(path("in.fap")) + " --size 64x48 --quiet --audio " +
              quote(path("long.wav")) + " -o " + quote(path("o.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--audio-tail hold repeats the last frame"), std::string::npos) << r.err;
  write_wav(path("short.wav"), 0.1);
  r = run("render " + quote(path("in.fap")) + " --size 64x48 --quiet --audio " +
          quote(path("short.wav")) + " -o " + quote(path("o.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  Ran help = run("render --help");
  EXPECT_NE(help.out.find("an hour of audio"), std::string::npos) << help.out;
}

// The coefficient cache goes to the user's cache folder, never beside the face file: a
// face in a read-only folder works and the folder is left as it was. --cache-dir and
// M4FACE_CACHE_DIR override the default.
TEST_F(CliHostilePlayer, CoefficientCacheGoesToTheUserCacheFolder) {
  const fs::path head = fs::path(M4FACE_BINARY_DIR) / "share/m4face/default_head";
  if (!fs::exists(head / "face.json")) GTEST_SKIP() << "the default head is not built";
  fs::copy(head, path("face"), fs::copy_options::recursive);
  for (const auto& e : fs::recursive_directory_iterator(path("face")))
    fs::permissions(e.path(),
                    fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                    fs::perm_options::remove);
  fs::permissions(path("face"),
                  fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                  fs::perm_options::remove);
  const std::vector<std::string> face_files = entries("face");
  write_synthetic_fap(path("in.fap"), 2);
  const std::string args = "export " + quote(path("in.fap")) + " --face " +
                           quote(path("face/face.json")) + " --frame 1 -o " + quote(path("p.obj"));
  auto cache_files = [&](const std::string& sub) {
    std::vector<std::string> names;
    if (!fs::exists(path(sub))) return names;
    for (const auto& e : fs::recursive_directory_iterator(path(sub)))
      if (e.path().filename().string().rfind("m4face-deform-", 0) == 0)
        names.push_back(e.path().string());
    return names;
  };
  const std::string env = "env -u M4FACE_CACHE_DIR -u XDG_CACHE_HOME HOME=" + quote(path("home"));
  Ran r = run(args, "", env + " XDG_CACHE_HOME=" + quote(path("xdg")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(entries("face"), face_files);
  EXPECT_EQ(cache_files("xdg/m4face").size(), 1u);
  r = run(args, "", env);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(cache_files("home/.cache/m4face").size(), 1u);
  r = run(args, "", env + " M4FACE_CACHE_DIR=" + quote(path("envcache")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(cache_files("envcache").size(), 1u);
  r = run(args + " --cache-dir " + quote(path("opt")), "",
          env + " M4FACE_CACHE_DIR=" + quote(path("envcache2")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(cache_files("opt").size(), 1u);
  EXPECT_TRUE(cache_files("envcache2").empty());
  // check --face takes --cache-dir too (exit 0 or 1 is the verdict; 2 would be usage).
  r = run("check --face " + quote(path("face/face.json")) + " --fap 19 --quick --quiet" +
              " --cache-dir " + quote(path("checkcache")),
          "", env + " M4FACE_CACHE_DIR=" + quote(path("envcache3")));
  EXPECT_LT(r.code, 2) << r.err;
  EXPECT_EQ(cache_files("checkcache").size(), 1u);
  EXPECT_TRUE(cache_files("envcache3").empty());
  // A stream check has no coefficients: --cache-dir there is a usage error.
  r = run("check " + quote(path("in.fap")) + " --cache-dir " + quote(path("x")));
  EXPECT_EQ(r.code, 2) << r.err;
  // A cache folder that is not a folder (here a file): --cache-dir names it, a usage
  // error; M4FACE_CACHE_DIR does, a warning and a run without the cache. The file stays.
  file("notafolder", "keep");
  r = run(args + " --cache-dir " + quote(path("notafolder")), "", env);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("exists and is not a folder"), std::string::npos) << r.err;
  r = run(args, "", env + " M4FACE_CACHE_DIR=" + quote(path("notafolder")));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: M4FACE_CACHE_DIR: "), std::string::npos) << r.err;
  EXPECT_EQ(slurp(path("notafolder")), "keep");
  EXPECT_EQ(entries("face"), face_files);
  fs::permissions(path("face"), fs::perms::owner_all, fs::perm_options::add);
}

// A face without the feature points it needs gets one error that lists every one.
TEST_F(CliHostilePlayer, MissingFeaturePointsAreListedInOneError) {
  file("head.obj", octahedron());
  file("face.json", R"({"version": 1, "unit_mm": 1, "parts": [{"name": "skin", "mesh": "head.obj"}],
 "feature_points": {"2.1": {"part": "skin", "vertex": 3}, "3.1": {"part": "skin", "vertex": 2},
                    "3.3": {"part": "skin", "vertex": 0}}})");
  write_synthetic_fap(path("in.fap"), 2);
  Ran r = run("export " + quote(path("in.fap")) + " --face " + quote(path("face.json")) +
              " --frame 0 -o " + quote(path("p.obj")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("35 required feature points are missing: 2.2, 2.3, 2.4,"), std::string::npos)
      << r.err;
  for (const char* fp : {"2.14", "3.5", "3.14", "4.6", "8.3", "8.4", "9.1", "9.15"})
    EXPECT_NE(r.err.find(std::string(" ") + fp), std::string::npos) << fp << ": " << r.err;
  EXPECT_EQ(r.err.find("3.2"), std::string::npos) << r.err;  // one eyelid pair is enough
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace m4face::cli_player_test
