# tests/cli_player/: `m4face render` and `m4face play` through the built program. The MP4
# files are checked with the FFmpeg libraries (tests/video's check_media); play runs in a
# window, under xvfb-run when there is no display.
m4face_test(test_cli_render
  SOURCES test_cli_render.cpp
  DEPS m4face_video_testing m4face_render m4face_drive m4face_face m4face_codec
  LABELS "cli;player;gl")
m4face_test(test_cli_render_batch
  SOURCES test_cli_render_batch.cpp
  DEPS m4face_video_testing
  LABELS "cli;player;gl")
m4face_test(test_cli_render_same
  SOURCES test_cli_render_same.cpp
  DEPS m4face_video_testing m4face_render m4face_drive m4face_face m4face_codec
  LABELS "cli;player;gl")
m4face_test(test_cli_play
  SOURCES test_cli_play.cpp
  DEPS m4face_render
  LABELS "cli;player;window"
  ENV SDL_AUDIODRIVER=dummy)
foreach(t test_cli_render test_cli_render_batch test_cli_render_same test_cli_play)
  target_compile_definitions(${t} PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(${t} m4face)
endforeach()

m4face_benchmark(bench_render_mp4
  SOURCES bench_render_mp4.cpp
  DEPS m4face_video m4face_video_testing m4face_render m4face_drive m4face_face m4face_codec)
if(TARGET m4face_default_head)
  add_dependencies(test_cli_render m4face_default_head)
  add_dependencies(test_cli_render_batch m4face_default_head)
  add_dependencies(test_cli_render_same m4face_default_head)
  add_dependencies(test_cli_play m4face_default_head)
endif()
if(TARGET bench_render_mp4)
  target_compile_definitions(bench_render_mp4 PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
  add_dependencies(bench_render_mp4 m4face)
endif()
m4face_test(test_cli_hostile_player
  SOURCES test_cli_hostile_player.cpp
  LABELS "cli;player;gl")
target_compile_definitions(test_cli_hostile_player PRIVATE M4FACE_CLI_PATH="${M4FACE_CLI}")
add_dependencies(test_cli_hostile_player m4face)
if(TARGET m4face_default_head)
  add_dependencies(test_cli_hostile_player m4face_default_head)
endif()
