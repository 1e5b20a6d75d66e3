# Tests of conformance/: the FAP probe (moved from player/drive).
if(TARGET m4face_conformance AND TARGET m4face_drive AND TARGET m4face_deform AND TARGET m4face_face)
  m4face_test(test_conformance_probe SOURCES test_probe.cpp DEPS m4face_conformance TIMEOUT 600)
endif()
