# tests/deform: the control-point design, Sibson coefficients, weighted DFFD, rigid and
# hybrid motion, real-time mode, the coefficient cache; fuzz targets for the override
# parser and the cache reader; the deformation benchmark.
set(M4FACE_DEFORM_PRIVATE ${PROJECT_SOURCE_DIR}/player/deform/src)
m4face_test(test_deform
  SOURCES test_sibson.cpp test_design.cpp test_deformer.cpp test_fast_path.cpp test_cache.cpp test_helpers.cpp
          test_default_head.cpp test_fold_guard.cpp test_normals.cpp test_fold_causes.cpp test_eye_clearance.cpp test_correctives.cpp
  DEPS m4face_deform m4face_face m4face_alloc_counter)
target_include_directories(test_deform PRIVATE ${M4FACE_DEFORM_PRIVATE})
m4face_benchmark(bench_deform SOURCES bench_deform.cpp DEPS m4face_deform m4face_face)
foreach(target fuzz_deform_overrides fuzz_deform_cache)
  m4face_fuzz(${target} SOURCES ${target}.cpp DEPS m4face_deform m4face_face
    CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  target_include_directories(${target}_replay PRIVATE ${M4FACE_DEFORM_PRIVATE})
  if(TARGET ${target})
    target_include_directories(${target} PRIVATE ${M4FACE_DEFORM_PRIVATE})
  endif()
endforeach()
