# tests/speech/: player/speech (phoneme -> viseme tables against espeak-ng's phoneme
# tables, synthesis, coarticulation, PocketSphinx on speech of known phonemes), spoken text
# on the default head, `m4face say` / `lipsync` / `play --say` through the program, the
# transcript parser's fuzz target, and the accuracy and speed benchmark.
m4face_test(test_speech SOURCES test_speech.cpp DEPS m4face_speech LABELS "speech")
m4face_test(test_speech_face SOURCES test_speech_face.cpp DEPS m4face_speech m4face_drive m4face_face
  LABELS "speech;player" TIMEOUT 600)
m4face_test(test_speech_cli SOURCES test_speech_cli.cpp
  DEPS m4face_speech m4face_video_testing m4face_codec
  LABELS "speech;cli;player;gl"
  ENV ASAN_OPTIONS=detect_leaks=0 SDL_AUDIODRIVER=dummy
  TIMEOUT 600)
# Leak detection is still off here: `m4face lipsync` without --text (PocketSphinx's
# allphone search) leaks the segment list that ps_seg_iter builds, 720 bytes per recording,
# though m4face calls ps_seg_iter once and runs it to its end. The default (fast) unwinder
# shows only libsphinxbase's __ckd_calloc__ in that stack, so the only possible suppression
# names every allocation of PocketSphinx, m4face's misuse included (the iterator that
# decode() left unfreed, fixed in player/speech/src/recognizer.cpp, had the same stack).
target_compile_definitions(test_speech_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_speech_cli m4face)
if(TARGET m4face_default_head)
  add_dependencies(test_speech_face m4face_default_head)
  add_dependencies(test_speech_cli m4face_default_head)
endif()

# Each public header compiles on its own.
file(GLOB M4FACE_SPEECH_HEADERS RELATIVE ${PROJECT_SOURCE_DIR}/player/speech/include
     CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/player/speech/include/m4face/speech/*.h)
set(M4FACE_SPEECH_HEADER_TUS)
foreach(h ${M4FACE_SPEECH_HEADERS})
  string(MAKE_C_IDENTIFIER ${h} id)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_${id}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"${h}\"\n")
  list(APPEND M4FACE_SPEECH_HEADER_TUS ${tu})
endforeach()
add_library(test_speech_headers OBJECT ${M4FACE_SPEECH_HEADER_TUS})
target_link_libraries(test_speech_headers PRIVATE m4face_speech)
m4face_target_options(test_speech_headers)

m4face_fuzz(fuzz_speech_text SOURCES fuzz_speech_text.cpp DEPS m4face_speech
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_speech_text)
target_compile_definitions(fuzz_speech_text_replay PRIVATE
  M4FACE_SPEECH_FUZZ_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/corpus/model")

m4face_benchmark(bench_speech SOURCES bench_speech.cpp DEPS m4face_speech)
if(TARGET bench_speech)
  target_compile_definitions(bench_speech PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(bench_speech m4face)
endif()
