# player/render/: the GL face renderer, the headless context (OSMesa or EGL, both opened
# with dlopen) and the GLFW window. Neither libGL nor libOSMesa is linked (docs/design.md §4):
# every GL function is loaded through the current context.
file(GLOB M4FACE_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(TARGET m4face_face)
  set(M4FACE_RENDER_FACE m4face_face)
endif()
m4face_library(m4face_render
  SOURCES ${M4FACE_RENDER_SOURCES}
  PUBLIC_DEPS m4face_fapu ${M4FACE_RENDER_FACE}
  PRIVATE_DEPS PNG::PNG glfw ${CMAKE_DL_LIBS})
if(NOT TARGET m4face_face)
  # Only FaceModel's fields are used, so its header suffices until m4face_face exists.
  target_include_directories(m4face_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../face/include>)
endif()
# The overlay's font (render/overlay.h): DejaVu Sans from Debian's fonts-dejavu-core, read at
# run time; the built-in bitmap font stands in when it is missing. stb_truetype comes from
# libstb-dev as a header (its implementation is compiled into overlay.cpp).
set(M4FACE_OVERLAY_FONT /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf CACHE FILEPATH
    "TrueType font of m4face play's overlay (Debian package fonts-dejavu-core)")
if(NOT EXISTS /usr/include/stb/stb_truetype.h)
  message(FATAL_ERROR "stb/stb_truetype.h is missing: apt-get install libstb-dev")
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/overlay.cpp PROPERTIES
  COMPILE_DEFINITIONS M4FACE_OVERLAY_FONT="${M4FACE_OVERLAY_FONT}")
