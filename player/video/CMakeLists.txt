# player/video/: the media layer of `m4face render` and `m4face play`: audio decoding and
# playback, H.264/AAC MP4 writing, PNG sequences and the render/encode frame pipeline.
# FFmpeg, SDL2 and libpng stay private to this module. No process state: progress and
# cancellation are the caller's callback and flag (the command's progress bar and signal
# handling are in tools/m4face).
file(GLOB M4FACE_VIDEO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_video
  SOURCES ${M4FACE_VIDEO_SOURCES}
  PUBLIC_DEPS m4face_fapu
  PRIVATE_DEPS PkgConfig::FFMPEG PNG::PNG Threads::Threads ${CMAKE_DL_LIBS})
# SDL2: its headers only. AudioPlayer opens libSDL2 with dlopen when a player is made
# (audio_player.cpp), so the video module does not load it, and the ~23 libraries it needs,
# for every render.
target_include_directories(m4face_video SYSTEM PRIVATE
  $<TARGET_PROPERTY:PkgConfig::SDL2,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(m4face_video PRIVATE
  $<TARGET_PROPERTY:PkgConfig::SDL2,INTERFACE_COMPILE_OPTIONS>)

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

# The same library as a module the m4face program opens with dlopen (module/README.md):
# libm4face_video.so, which exports one symbol, and m4face_video_shim, the program's
# stand-ins for the module's free and static functions (with the frame-size helpers, which
# need no FFmpeg, compiled in). Programs linking m4face::video are unaffected.
if(TARGET m4face_video)
  set_target_properties(m4face_video m4face_fapu PROPERTIES POSITION_INDEPENDENT_CODE ON)
  file(RELATIVE_PATH M4FACE_MODULE_RELDIR ${CMAKE_INSTALL_FULL_BINDIR}
       ${CMAKE_INSTALL_FULL_LIBDIR}/m4face)
  set(M4FACE_MODULE_RELDIR ${M4FACE_MODULE_RELDIR} CACHE INTERNAL "")
  add_library(m4face_video_module MODULE module/module_entry.cpp)
  target_link_libraries(m4face_video_module PRIVATE m4face_video)
  target_compile_definitions(m4face_video_module PRIVATE M4FACE_VERSION="${PROJECT_VERSION}")
  target_link_options(m4face_video_module PRIVATE
    LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/module/module.map
    LINKER:--exclude-libs,ALL LINKER:-Bsymbolic LINKER:--as-needed
    # Every symbol resolved at link time, except in sanitizer builds (whose runtime may be
    # the program's alone).
    $<$<NOT:$<BOOL:${M4FACE_SANITIZE}>>:LINKER:--no-undefined>)
  set_property(TARGET m4face_video_module APPEND PROPERTY LINK_DEPENDS
               ${CMAKE_CURRENT_SOURCE_DIR}/module/module.map)
  m4face_target_options(m4face_video_module)
  # Where the program looks for it (next to bin/ as installed, the same in the build tree).
  set_target_properties(m4face_video_module PROPERTIES
    OUTPUT_NAME m4face_video PREFIX lib
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin/${M4FACE_MODULE_RELDIR})
  install(TARGETS m4face_video_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/m4face)

  add_library(m4face_video_shim OBJECT module/module_shim.cpp src/frame_sink.cpp)
  target_include_directories(m4face_video_shim PUBLIC
    ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/module/include)
  target_link_libraries(m4face_video_shim PUBLIC m4face_fapu ${CMAKE_DL_LIBS})
  target_compile_definitions(m4face_video_shim PRIVATE
    M4FACE_VERSION="${PROJECT_VERSION}" M4FACE_MODULE_RELDIR="${M4FACE_MODULE_RELDIR}"
    M4FACE_VIDEO_MODULE_FILE="libm4face_video.so")
  m4face_target_options(m4face_video_shim)
  add_dependencies(m4face_video_shim m4face_video_module)
endif()
