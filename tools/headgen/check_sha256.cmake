# cmake -DFILE=... -DEXPECTED=... -P check_sha256.cmake: fails the build step with a clear
# message when the default head's source is not the file the feature-point table is for.
file(SHA256 ${FILE} actual)
if(NOT actual STREQUAL EXPECTED)
  message(FATAL_ERROR "${FILE} has sha256 ${actual}, expected ${EXPECTED}: the default head's "
                      "feature-point table is made for that exact file (Debian assimp-testmodels)")
endif()
