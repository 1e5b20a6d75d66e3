# m4face_headgen: converts the MakeHuman head (Debian assimp-testmodels) into the default
# face at build time, into ${M4FACE_DEFAULT_HEAD_DIR}. The converted mesh is never
# committed; the feature-point table (feature_points.json) is.
add_executable(m4face_headgen headgen.cpp head_parts.cpp)
target_link_libraries(m4face_headgen PRIVATE m4face_fapu m4face_face OpenMeshCore assimp::assimp PNG::PNG nlohmann_json::nlohmann_json)
m4face_target_options(m4face_headgen)

set(M4FACE_HUMAN_ZAE /usr/share/assimp/models/Collada/human.zae CACHE FILEPATH
    "The MakeHuman base mesh the default head is made from (Debian package assimp-testmodels)")
set(M4FACE_HUMAN_ZAE_SHA256 567a85e7c8023e28626e60ea057da69f83a48364f496854df11901d732ca54c3)
if(NOT EXISTS ${M4FACE_HUMAN_ZAE})
  message(WARNING "${M4FACE_HUMAN_ZAE} is missing, so the default head is not built. "
                  "Install it with: apt-get install assimp-testmodels")
  return()
endif()
set(out ${M4FACE_DEFAULT_HEAD_DIR})
add_custom_command(
  OUTPUT ${out}/face.json
  COMMAND ${CMAKE_COMMAND} -DFILE=${M4FACE_HUMAN_ZAE} -DEXPECTED=${M4FACE_HUMAN_ZAE_SHA256}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sha256.cmake
  COMMAND m4face_headgen --source ${M4FACE_HUMAN_ZAE} --table ${CMAKE_CURRENT_SOURCE_DIR}/feature_points.json
          --out ${out}
  DEPENDS m4face_headgen ${CMAKE_CURRENT_SOURCE_DIR}/feature_points.json ${M4FACE_HUMAN_ZAE}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_sha256.cmake
  COMMENT "Building the default head from ${M4FACE_HUMAN_ZAE}"
  VERBATIM)
add_custom_target(m4face_default_head ALL DEPENDS ${out}/face.json)
install(DIRECTORY ${out} DESTINATION ${CMAKE_INSTALL_DATADIR}/m4face)
