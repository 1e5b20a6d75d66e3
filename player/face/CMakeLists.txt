# player/face: the face model (flat arrays), face files, feature points, functional regions
# and the default head. OpenMesh and Assimp are used at load time only.
file(GLOB M4FACE_FACE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_face SOURCES ${M4FACE_FACE_SOURCES}
  PUBLIC_DEPS m4face_fapu)
