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
