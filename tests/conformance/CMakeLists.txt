# conformance/ tests. Stream half (issue 13): the stream and bitstream checks and frame
# hashes (unit), `m4face check STREAM` through the program (integration), and a fuzz
# target over check_stream (it re-encodes what it decodes, so it gets its own).
m4face_test(test_conformance_stream SOURCES test_conformance_stream.cpp
  DEPS m4face_conformance m4face_codec)
m4face_test(test_cli_check_stream SOURCES test_cli_check_stream.cpp
  DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_check_stream PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_check_stream m4face)
m4face_fuzz(fuzz_check_stream SOURCES fuzz_check_stream.cpp DEPS m4face_conformance
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_check_stream)
# Tests of conformance/: the FAP probe (moved from player/drive) and the face checks, on
# the procedural and default heads and on faces generated as files (test_faces.h).
if(TARGET m4face_conformance AND TARGET m4face_drive AND TARGET m4face_deform AND TARGET m4face_face)
  m4face_test(test_conformance_probe SOURCES test_probe.cpp DEPS m4face_conformance TIMEOUT 600)
  # Jaw and lower lip (issue 15): the rule on the default head, and the samples' figures.
  m4face_test(test_jaw_lip SOURCES test_jaw_lip.cpp DEPS m4face_conformance m4face_codec)
  m4face_test(test_conformance_face SOURCES test_face.cpp
    DEPS m4face_conformance OpenMeshCore OpenMeshTools TIMEOUT 900)
  if(TARGET m4face)
    m4face_test(test_check_face_cli SOURCES test_check_face_cli.cpp
      DEPS m4face_face nlohmann_json::nlohmann_json TIMEOUT 600)
    target_compile_definitions(test_check_face_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
    add_dependencies(test_check_face_cli m4face)
  endif()
  m4face_benchmark(bench_face_check SOURCES bench_face_check.cpp DEPS m4face_conformance)
  # The benchmark's faces as files, to time `m4face check --face` on them.
  m4face_benchmark(write_check_faces SOURCES write_check_faces.cpp
    DEPS m4face_face OpenMeshCore OpenMeshTools)
  # Fold counts of every single FAP at 1/8 .. the limits, guard on and off (issue 15).
  m4face_benchmark(fold_table SOURCES fold_table.cpp
    DEPS m4face_conformance OpenMeshCore OpenMeshTools)
  # One FAP value's folded triangles, their corners and control points (issue 15).
  m4face_benchmark(fold_cause SOURCES fold_cause.cpp
    DEPS m4face_conformance OpenMeshCore OpenMeshTools)
  # The fold guard's stages along the ramps that fail fap.continuity (issue 15).
  m4face_benchmark(guard_ramp SOURCES guard_ramp.cpp
    DEPS m4face_conformance OpenMeshCore OpenMeshTools)
endif()
# Tests of conformance/: the HTML report's text, and the report `m4face check --report`
# writes (the command's cmd_player_check_report.cpp, linked into the test alone) opened
# in headless chromium (skipped when chromium is not installed).
m4face_test(test_conformance_html SOURCES test_html_report.cpp DEPS m4face_conformance)
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face_render)
  m4face_test(test_conformance_report
    SOURCES test_report_browser.cpp ${PROJECT_SOURCE_DIR}/tools/m4face/cmd_player_check_report.cpp
    DEPS m4face_conformance m4face_render m4face_drive m4face_face CLI11::CLI11
    LABELS "conformance;gl;browser" TIMEOUT 600)
  target_include_directories(test_conformance_report PRIVATE ${PROJECT_SOURCE_DIR}/tools/m4face)
endif()
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face_render)
  m4face_benchmark(bench_report
    SOURCES bench_report.cpp ${PROJECT_SOURCE_DIR}/tools/m4face/cmd_player_check_report.cpp
    DEPS m4face_conformance m4face_render m4face_drive m4face_face CLI11::CLI11)
  if(TARGET bench_report)
    target_include_directories(bench_report PRIVATE ${PROJECT_SOURCE_DIR}/tools/m4face)
  endif()
endif()
