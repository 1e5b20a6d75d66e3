# Integration tests through the built m4face program.
m4face_test(test_cli_info SOURCES test_cli_info.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_info PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_info m4face)
m4face_test(test_cli_hostile SOURCES test_cli_hostile.cpp)
target_compile_definitions(test_cli_hostile PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_hostile m4face)
