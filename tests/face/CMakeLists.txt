# Tests of player/face: the model helpers, the procedural head, regions, face files, the
# default head and its table, golden images, `m4face face`, the description fuzzer and the
# load-time benchmark.
m4face_test(test_face_model
  SOURCES test_procedural_head.cpp test_regions.cpp test_symmetry.cpp test_topology.cpp
  DEPS m4face_face)
m4face_test(test_face_loader
  SOURCES test_face_loader.cpp
  DEPS m4face_face)
m4face_test(test_face_default_head
  SOURCES test_default_head.cpp
  DEPS m4face_face nlohmann_json::nlohmann_json)
if(TARGET m4face_default_head)
  add_dependencies(test_face_default_head m4face_default_head)
endif()
if(TARGET m4face_render)
  m4face_test(test_face_golden
    SOURCES test_face_golden.cpp
    DEPS m4face_face m4face_render
    LABELS gl)
  if(TARGET m4face_default_head)
    add_dependencies(test_face_golden m4face_default_head)
  endif()
  if(TARGET m4face_drive)
    m4face_test(test_face_looks
      SOURCES test_face_looks.cpp
      DEPS m4face_face m4face_render m4face_drive m4face_codec
      LABELS gl)
    if(TARGET m4face_default_head)
      add_dependencies(test_face_looks m4face_default_head)
    endif()
    # complete_face on skin-only faces, as pictures (the coarse face needs OpenMeshTools).
    m4face_test(test_face_complete_looks
      SOURCES test_complete_looks.cpp
      DEPS m4face_face m4face_render m4face_drive m4face_codec OpenMeshCore OpenMeshTools
      LABELS gl)
  endif()
endif()
# complete_face on skin-only and coarse faces; the added parts driven by their FAPs.
if(TARGET m4face_drive)
  m4face_test(test_face_complete
    SOURCES test_complete.cpp
    DEPS m4face_face m4face_drive m4face_codec OpenMeshCore OpenMeshTools)
  if(TARGET m4face_default_head)
    add_dependencies(test_face_complete m4face_default_head)
  endif()
endif()
m4face_test(test_face_cli
  SOURCES test_face_cli.cpp
  DEPS m4face_face m4face_render nlohmann_json::nlohmann_json
  LABELS cli)
target_compile_definitions(test_face_cli PRIVATE M4FACE_CLI="$<TARGET_FILE:m4face>")
add_dependencies(test_face_cli m4face)
m4face_fuzz(fuzz_face_description
  SOURCES fuzz_face_description.cpp
  DEPS m4face_face
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_face_description)
m4face_fuzz(fuzz_mesh_loader
  SOURCES fuzz_mesh_loader.cpp
  DEPS m4face_face
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_mesh_loader)
m4face_benchmark(bench_face
  SOURCES bench_face.cpp
  DEPS m4face_face)

# Every public header compiles on its own: m4face_header_check (cmake/M4face.cmake).
