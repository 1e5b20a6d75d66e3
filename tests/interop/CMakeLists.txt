# Tests of player/interop: ARKit captures (unit tests, fuzz targets), the glTF export on
# the default head (poses against the OBJ export, timing, Assimp, the Khronos validator)
# and `m4face convert` through the command line.
m4face_test(test_interop_arkit SOURCES test_arkit.cpp DEPS m4face_interop)
m4face_fuzz(fuzz_arkit_csv SOURCES fuzz_arkit_csv.cpp DEPS m4face_interop
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_arkit_csv)
m4face_fuzz(fuzz_arkit_json SOURCES fuzz_arkit_json.cpp DEPS m4face_interop
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_arkit_json)
if(TARGET m4face)
  m4face_test(test_interop_convert_cli SOURCES test_convert_cli.cpp DEPS m4face_interop TIMEOUT 600)
  target_compile_definitions(test_interop_convert_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(test_interop_convert_cli m4face)
endif()
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  m4face_test(test_interop_gltf SOURCES test_gltf.cpp
    DEPS m4face_interop m4face_face assimp::assimp Eigen3::Eigen nlohmann_json::nlohmann_json
    TIMEOUT 900)
  target_compile_definitions(test_interop_gltf PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(test_interop_gltf m4face)
  m4face_test(test_interop_gltf_rig SOURCES test_gltf_rig.cpp
    DEPS m4face_interop m4face_face Eigen3::Eigen nlohmann_json::nlohmann_json TIMEOUT 900)
  add_test(NAME interop_gltf_validator
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/validate_gltf.sh ${M4FACE_CLI} ${PROJECT_SOURCE_DIR}
            ${M4FACE_SHARED_DIR} ${CMAKE_CURRENT_BINARY_DIR}/validator)
  set_tests_properties(interop_gltf_validator PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
endif()
