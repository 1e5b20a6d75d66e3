# Integration tests through the built m4face program.
m4face_test(test_cli_info SOURCES test_cli_info.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_info PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_info m4face)

# The command's process state: the progress bar and the signal handling (tools/m4face).
m4face_test(test_cli_process
  SOURCES test_cli_progress_bar.cpp test_cli_interrupt.cpp
          ${PROJECT_SOURCE_DIR}/tools/m4face/progress_bar.cpp
          ${PROJECT_SOURCE_DIR}/tools/m4face/interrupt.cpp
  DEPS m4face_base)
target_include_directories(test_cli_process PRIVATE ${PROJECT_SOURCE_DIR}/tools/m4face)
m4face_test(test_cli_hostile SOURCES test_cli_hostile.cpp)
target_compile_definitions(test_cli_hostile PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_hostile m4face)
