# Tests of player/render/. Mesa's leaks are suppressed by name (cmake/lsan.supp), with leak
# detection on (docs/design.md §4, §5).
m4face_test(test_render_image SOURCES test_render_image.cpp DEPS m4face_render LABELS render)
m4face_test(test_render_normals SOURCES test_render_normals.cpp DEPS m4face_render LABELS render)
m4face_test(test_render_offscreen SOURCES test_render_offscreen.cpp DEPS m4face_render m4face_alloc_counter
  LABELS render)
target_include_directories(test_render_offscreen PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../player/render/src)
target_compile_definitions(test_render_offscreen PRIVATE
  M4FACE_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
m4face_test(test_render_cull SOURCES test_render_cull.cpp DEPS m4face_render
  LABELS render)
m4face_test(test_render_order SOURCES test_render_order.cpp DEPS m4face_render
  LABELS render)
m4face_test(test_render_blend SOURCES test_render_blend.cpp DEPS m4face_render
  LABELS render)
m4face_test(test_render_overlay SOURCES test_render_overlay.cpp DEPS m4face_render
  LABELS render)
m4face_test(test_render_window SOURCES test_render_window.cpp DEPS m4face_render
  LABELS window)
m4face_benchmark(bench_render SOURCES bench_render.cpp DEPS m4face_render)
m4face_fuzz(fuzz_png SOURCES fuzz_png.cpp DEPS m4face_render
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_png)
# Each public header compiles on its own: m4face_header_check (cmake/M4face.cmake).
# The renderer's private helpers (CPU mip levels) are tested directly.
target_include_directories(test_render_image PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../player/render/src)
