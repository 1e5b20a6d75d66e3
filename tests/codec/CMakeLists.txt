# codec/ tests: the .fap text reader and writer, stream sniffing, interpolation rules,
# the shared samples, a fuzz target and a reading benchmark.
m4face_test(test_fap_text
  SOURCES test_fap_text_reader.cpp test_fap_text_writer.cpp test_fap_adversarial.cpp
          test_fap_samples.cpp test_stream.cpp test_interpolate.cpp
  DEPS m4face_codec)
m4face_test(test_fap_text_alloc SOURCES test_fap_text_alloc.cpp DEPS m4face_codec m4face_alloc_counter)
m4face_fuzz(fuzz_fap_text SOURCES fuzz_fap_text.cpp DEPS m4face_codec
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_fap_text)
m4face_benchmark(bench_fap_text SOURCES bench_fap_text.cpp DEPS m4face_codec)

# The binary FBA bitstream (issue 3): bits and arithmetic coder, synthetic round trips,
# golden bytes, adversarial tests, the shared samples; fuzz targets; codec benchmark.
m4face_test(test_fba
  SOURCES test_fba_bits.cpp test_fba_roundtrip.cpp test_fba_streams.cpp
  DEPS m4face_codec)
m4face_fuzz(fuzz_fba_decode SOURCES fuzz_fba_decode.cpp DEPS m4face_codec
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_fba_decode)
m4face_fuzz(fuzz_fba_roundtrip SOURCES fuzz_fba_roundtrip.cpp DEPS m4face_codec
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_fba_roundtrip)
m4face_benchmark(bench_fba SOURCES bench_fba.cpp DEPS m4face_codec)
if(TARGET m4face)
  m4face_test(test_fba_cli SOURCES test_fba_cli.cpp DEPS m4face_codec)
  target_compile_definitions(test_fba_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(test_fba_cli m4face)
endif()
