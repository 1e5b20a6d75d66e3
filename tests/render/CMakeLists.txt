# Tests of player/render/. GL tests run without leak detection: Mesa leaks by design
# (TOOLCHAIN.md §4, §6).
m4face_test(test_render_image SOURCES test_render_image.cpp DEPS m4face_render LABELS render)
m4face_test(test_render_normals SOURCES test_render_normals.cpp DEPS m4face_render LABELS render)
m4face_test(test_render_offscreen SOURCES test_render_offscreen.cpp DEPS m4face_render
  LABELS "render;gl" ENV ASAN_OPTIONS=detect_leaks=0)
target_compile_definitions(test_render_offscreen PRIVATE
  M4FACE_RENDER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
m4face_test(test_render_window SOURCES test_render_window.cpp DEPS m4face_render
  LABELS "render;window" ENV ASAN_OPTIONS=detect_leaks=0)
m4face_benchmark(bench_render SOURCES bench_render.cpp DEPS m4face_render)
