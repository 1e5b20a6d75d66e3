# player/video/: the media layer of `m4face render` and `m4face play`: audio decoding and
# playback, H.264/AAC MP4 writing, PNG sequences and the render/encode frame pipeline.
# FFmpeg, SDL2 and libpng stay private to this module. No process state: progress and
# cancellation are the caller's callback and flag (the command's progress bar and signal
# handling are in tools/m4face).
file(GLOB M4FACE_VIDEO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_video
  SOURCES ${M4FACE_VIDEO_SOURCES}
  PUBLIC_DEPS m4face_fapu
  PRIVATE_DEPS PkgConfig::FFMPEG PkgConfig::SDL2 PNG::PNG Threads::Threads)
