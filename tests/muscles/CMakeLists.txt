# Tests of the muscle driver (player/drive/muscles.h, muscle_files.h): the model, the
# default set and expressions on the default head, the file formats, the CLI.
if(NOT M4FACE_DRIVE_HAS_ENGINE)
  return()
endif()
m4face_test(test_muscles
  SOURCES test_muscle_model.cpp test_muscle_files.cpp test_muscle_driver.cpp
  DEPS m4face_drive m4face_alloc_counter TIMEOUT 600)
if(TARGET m4face)
  m4face_test(test_muscles_cli SOURCES test_muscles_cli.cpp DEPS m4face_drive TIMEOUT 600)
  target_compile_definitions(test_muscles_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(test_muscles_cli m4face)
endif()
if(TARGET m4face_render)
  # The contact sheet: the six expressions by muscles beside the same from FAP 2, written
  # into the build folder (muscle_expressions.png), never committed.
  m4face_test(test_muscles_sheet SOURCES test_muscle_sheet.cpp DEPS m4face_drive m4face_render
    TIMEOUT 600)
  target_compile_definitions(test_muscles_sheet PRIVATE
    M4FACE_SHEET_PATH="${CMAKE_CURRENT_BINARY_DIR}/muscle_expressions.png")
endif()
foreach(f muscle_set_json waters_muscles muscle_expressions muscle_animation)
  m4face_fuzz(fuzz_${f} SOURCES fuzz_${f}.cpp DEPS m4face_drive
    CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_${f})
endforeach()
m4face_benchmark(bench_muscles SOURCES bench_muscles.cpp DEPS m4face_drive)
