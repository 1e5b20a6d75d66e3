m4face_test(test_fapu SOURCES test_tables.cpp test_compute_fapus.cpp DEPS m4face_fapu)
