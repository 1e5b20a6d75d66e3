# Tests of player/drive. The core tests need nothing but fapu/ and codec/; the driver,
# conformance and export tests run when the face and deformation engine are built.
m4face_test(test_drive_core
  SOURCES test_routing.cpp test_high_level.cpp test_resolver.cpp test_timing.cpp test_motion.cpp
  DEPS m4face_drive)
if(M4FACE_DRIVE_HAS_ENGINE)
  m4face_test(test_drive_engine
    SOURCES test_driver.cpp test_conformance.cpp test_export.cpp
    DEPS m4face_drive TIMEOUT 600)
endif()
