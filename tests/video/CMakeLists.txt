# tests/video/: the media layer (player/video). Audio tests use SDL's dummy driver; every
# test writes into its own folder under the build tree.
add_library(m4face_video_testing STATIC media_check.cpp)
target_include_directories(m4face_video_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(m4face_video_testing PUBLIC m4face_video PRIVATE PkgConfig::FFMPEG)
target_compile_definitions(m4face_video_testing PRIVATE M4FACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
m4face_target_options(m4face_video_testing)

m4face_test(test_video
  SOURCES test_audio_reader.cpp test_mp4_writer.cpp test_png_sequence.cpp test_pipeline.cpp
  DEPS m4face_video m4face_video_testing PkgConfig::FFMPEG PNG::PNG Threads::Threads
  LABELS video)
# The colour conversion is private to player/video (the static library holds it): tested
# through its header in the source folder.
m4face_test(test_color_convert
  SOURCES test_color_convert.cpp
  DEPS m4face_video m4face_video_testing PkgConfig::FFMPEG
  LABELS video)
target_include_directories(test_color_convert PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../player/video/src)
if(M4FACE_LIBYUV_INCLUDE_DIR AND M4FACE_LIBYUV_LIBRARY)
  target_compile_definitions(test_color_convert PRIVATE M4FACE_HAVE_LIBYUV=1)
endif()
m4face_test(test_video_audio_player
  SOURCES test_audio_player.cpp
  DEPS m4face_video m4face_video_testing
  LABELS video
  ENV SDL_AUDIODRIVER=dummy)

m4face_fuzz(fuzz_audio_reader
  SOURCES fuzz_audio_reader.cpp
  DEPS m4face_video
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_audio_reader)

m4face_benchmark(bench_video
  SOURCES bench_video.cpp
  DEPS m4face_video m4face_video_testing PkgConfig::FFMPEG)
target_include_directories(bench_video PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../player/video/src)
