# The installed library: `cmake --install` into a temporary prefix, then the program in
# consumer/ (a project of its own, find_package and pkg-config only) is configured, built
# against that prefix and run. Needs the player (the consumer renders the default head).
if(NOT M4FACE_PLAYER OR NOT TARGET m4face_default_head)
  return()
endif()
set(m4face_consumer_flags "")
if(M4FACE_SANITIZE)
  set(m4face_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    -DBUILD_TYPE=$<CONFIG>
    -DFLAGS=${m4face_consumer_flags}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
# The install step copies every module's archive: alone, so that it does not race a build.
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600 LABELS "install;gl")
# Leak detection stays on. The consumer is built outside the project, without
# cmake/sanitizer_defaults.cpp, so it is given the project's suppressions here (the
# installed m4face reads them itself).
if(M4FACE_SANITIZE)
  set_tests_properties(install_consumer PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/cmake/lsan.supp")
endif()
