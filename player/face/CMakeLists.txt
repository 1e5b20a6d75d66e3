# player/face: the face model (flat arrays), face files, feature points, functional regions
# and the default head. OpenMesh and Assimp are used at load time only.
file(GLOB M4FACE_FACE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_face SOURCES ${M4FACE_FACE_SOURCES}
  PUBLIC_DEPS m4face_fapu
  PRIVATE_DEPS OpenMeshCore assimp::assimp PNG::PNG nlohmann_json::nlohmann_json)
# Where the build writes the default head (tools/headgen); the library looks here first,
# then in ../share/m4face/default_head next to the running executable, then where
# `cmake --install` puts it under the configured prefix (face_loader.h).
set(M4FACE_DEFAULT_HEAD_DIR ${PROJECT_BINARY_DIR}/share/m4face/default_head CACHE INTERNAL "")
target_compile_definitions(m4face_face PRIVATE
  M4FACE_BUILD_DEFAULT_HEAD_DIR="${M4FACE_DEFAULT_HEAD_DIR}"
  M4FACE_INSTALL_DEFAULT_HEAD_DIR="${CMAKE_INSTALL_FULL_DATADIR}/m4face/default_head")
