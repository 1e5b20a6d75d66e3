# Tests of conformance/: the HTML report's text, and the report `m4face check --report`
# writes (the command's cmd_player_check_report.cpp, linked into the test alone) opened
# in headless chromium (skipped when chromium is not installed).
m4face_test(test_conformance_html SOURCES test_html_report.cpp DEPS m4face_conformance)
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face_render)
  m4face_test(test_conformance_report
    SOURCES test_report_browser.cpp ${PROJECT_SOURCE_DIR}/tools/m4face/cmd_player_check_report.cpp
    DEPS m4face_conformance m4face_render m4face_drive m4face_face CLI11::CLI11
    LABELS "conformance;gl;browser" TIMEOUT 600
    ENV ASAN_OPTIONS=detect_leaks=0)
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
