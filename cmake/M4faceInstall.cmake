# `cmake --install`: the package config (find_package(m4face) with the targets
# m4face::<module> and m4face::player), its version file, and m4face-codec.pc for
# pkg-config users of the codec. The modules install themselves (m4face_install_module).
include(CMakePackageConfigHelpers)

set(M4FACE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/m4face CACHE STRING
    "Where the package config is installed, relative to the prefix")
set(M4FACE_INSTALL_DEFAULT_HEAD_DIR ${CMAKE_INSTALL_DATADIR}/m4face/default_head)

# The optional modules whose third-party packages the config must find again.
set(M4FACE_HAS_SPEECH OFF)
set(M4FACE_HAS_INTEROP OFF)
if(TARGET m4face_speech)
  set(M4FACE_HAS_SPEECH ON)
endif()
if(TARGET m4face_interop)
  set(M4FACE_HAS_INTEROP ON)
endif()

install(EXPORT m4face-targets NAMESPACE m4face:: DESTINATION ${M4FACE_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/m4faceConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/m4faceConfig.cmake
  INSTALL_DESTINATION ${M4FACE_INSTALL_CMAKEDIR}
  PATH_VARS M4FACE_INSTALL_DEFAULT_HEAD_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/m4faceConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/m4faceConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/m4faceConfigVersion.cmake
        DESTINATION ${M4FACE_INSTALL_CMAKEDIR})

# The .pc file finds its prefix from its own place, so an installed tree can be moved.
file(RELATIVE_PATH m4face_pc_up /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" m4face_pc_up "${m4face_pc_up}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/m4face-codec.pc.in ${PROJECT_BINARY_DIR}/m4face-codec.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/m4face-codec.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
