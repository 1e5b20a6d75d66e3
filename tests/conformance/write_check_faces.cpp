// Writes the faces the face-check benchmark uses as files `m4face check --face` reads, so
// the command itself can be timed on them (bench_face_check times the library):
//   build/bench/write_check_faces DIR   ->  DIR/procedural/face.json (the procedural head)
//                                           DIR/dense/face.json (its skin subdivided three
//                                           times, about 100k vertices: BM_CheckDense100k)
//                                           DIR/coarse/face.json (coarse_face.h: about 100
//                                           vertices, no neck or eyes)
//                                           DIR/skin/face.json (the procedural head's skin
//                                           alone: a face m4face completes)
//   time build/bin/m4face check --face DIR/dense/face.json --json --quiet
#include <cstdio>
#include <string>

#include "coarse_face.h"
#include "m4face/face/procedural_head.h"
#include "test_faces.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_check_faces DIR\n");
    return 2;
  }
  using namespace m4face;
  const std::string dir = argv[1];
  conformance::testing::write_face(face::make_procedural_head(), dir + "/procedural");
  const face::FaceModel dense = conformance::testing::subdivided_head(3);
  conformance::testing::write_face(dense, dir + "/dense");
  conformance::testing::write_face(conformance::testing::coarse_head(100), dir + "/coarse");
  conformance::testing::WriteOptions skin;
  skin.skin_only = true;
  conformance::testing::write_face(face::make_procedural_head(), dir + "/skin", skin);
  std::printf(
      "%s/procedural/face.json\n%s/dense/face.json (%zu vertices)\n%s/coarse/face.json\n"
      "%s/skin/face.json\n",
      dir.c_str(), dir.c_str(), dense.vertex_count(), dir.c_str(), dir.c_str());
  return 0;
}
