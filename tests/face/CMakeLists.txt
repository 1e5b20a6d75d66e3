# Tests of player/face: the model helpers, the procedural head, regions.
m4face_test(test_face_model
  SOURCES test_procedural_head.cpp test_regions.cpp test_symmetry.cpp
  DEPS m4face_face)
