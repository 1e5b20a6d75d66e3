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

# libyuv (Debian libyuv-dev) for the RGBA to YUV 4:2:0 conversion of Mp4Writer, about 15x
# faster than libswscale, which stays the reference and the fallback (color_convert.h).
# No CMake or pkg-config file ships with it; linked by path, so the exported static
# library names it for consumers too.
if(TARGET m4face_video)
  find_path(M4FACE_LIBYUV_INCLUDE_DIR libyuv/convert.h)
  find_library(M4FACE_LIBYUV_LIBRARY yuv)
  if(M4FACE_LIBYUV_INCLUDE_DIR AND M4FACE_LIBYUV_LIBRARY)
    target_include_directories(m4face_video SYSTEM PRIVATE ${M4FACE_LIBYUV_INCLUDE_DIR})
    target_link_libraries(m4face_video PRIVATE ${M4FACE_LIBYUV_LIBRARY})
    target_compile_definitions(m4face_video PRIVATE M4FACE_HAVE_LIBYUV=1)
  else()
    message(STATUS "libyuv not found (Debian: libyuv-dev): MP4 colour conversion by libswscale")
  endif()
endif()
