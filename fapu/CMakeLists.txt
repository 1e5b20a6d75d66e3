# fapu/: the standard's tables and the FAPU computation. Standard library only (and base/).
file(GLOB M4FACE_FAPU_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_fapu SOURCES ${M4FACE_FAPU_SOURCES} PUBLIC_DEPS m4face_base)
