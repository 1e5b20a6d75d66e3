# Tests of player/drive. The core tests need nothing but fapu/ and codec/; the driver
# and export tests run when the face and deformation engine are built.
m4face_test(test_drive_core
  SOURCES test_routing.cpp test_high_level.cpp test_resolver.cpp test_timing.cpp test_motion.cpp
  DEPS m4face_drive)
if(M4FACE_DRIVE_HAS_ENGINE)
  m4face_test(test_drive_engine
    SOURCES test_driver.cpp test_export.cpp
    DEPS m4face_drive m4face_alloc_counter TIMEOUT 600)
endif()
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face_render)
  m4face_test(test_drive_pictures SOURCES test_pictures.cpp DEPS m4face_drive m4face_render
    TIMEOUT 600)
endif()
if(M4FACE_DRIVE_HAS_ENGINE AND TARGET m4face)
  m4face_test(test_drive_cli SOURCES test_export_cli.cpp DEPS m4face_face TIMEOUT 600)
  target_compile_definitions(test_drive_cli PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(test_drive_cli m4face)
endif()
# Each public header compiles on its own: m4face_header_check (cmake/M4face.cmake).
m4face_fuzz(fuzz_drive_overrides SOURCES fuzz_overrides.cpp DEPS m4face_drive
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_drive_overrides)
if(M4FACE_DRIVE_HAS_ENGINE)
  m4face_benchmark(bench_drive SOURCES bench_drive.cpp DEPS m4face_drive)
endif()
