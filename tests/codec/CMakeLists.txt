# codec/ tests: the .fap text reader and writer, stream sniffing, interpolation rules,
# the shared samples, a fuzz target and a reading benchmark.
m4face_test(test_fap_text
  SOURCES test_fap_text_reader.cpp test_fap_text_writer.cpp test_fap_adversarial.cpp
          test_fap_samples.cpp test_stream.cpp test_interpolate.cpp
  DEPS m4face_codec)
m4face_fuzz(fuzz_fap_text SOURCES fuzz_fap_text.cpp DEPS m4face_codec
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_fap_text)
m4face_benchmark(bench_fap_text SOURCES bench_fap_text.cpp DEPS m4face_codec)
