# The m4face command-line program. Subcommands live in m4face/cmd_*.cpp and register
# themselves; cmd_player_*.cpp need the player modules. It needs CLI11 and nlohmann_json,
# which a codec-only build may lack: then only the libraries are built.
if(NOT CLI11_FOUND OR NOT nlohmann_json_FOUND)
  message(WARNING "CLI11 or nlohmann_json not found (Debian: libcli11-dev nlohmann-json3-dev): "
                  "the m4face command is not built, only the libraries")
  return()
endif()
file(GLOB M4FACE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/m4face/*.cpp)
if(NOT M4FACE_PLAYER)
  list(FILTER M4FACE_CLI_SOURCES EXCLUDE REGEX "cmd_player_[^/]*\\.cpp$")
endif()
add_executable(m4face ${M4FACE_CLI_SOURCES})
target_link_libraries(m4face PRIVATE m4face_codec m4face_fapu CLI11::CLI11 nlohmann_json::nlohmann_json)
if(M4FACE_PLAYER)
  # The program takes player/video and the speech engines as modules it opens with dlopen
  # (player/video/module/README.md): the shims stand in for them, and --as-needed drops the
  # libraries that m4face_speech's link line still names.
  set(m4face_cli_video m4face_video)
  if(TARGET m4face_video_shim)
    set(m4face_cli_video m4face_video_shim)
    target_link_options(m4face PRIVATE LINKER:--as-needed)
    add_dependencies(m4face m4face_video_module)
    if(TARGET m4face_speech_shim)  # espeak-ng and PocketSphinx: player/speech/module
      list(APPEND m4face_cli_video m4face_speech_shim)
      add_dependencies(m4face m4face_speech_module)
    endif()
  endif()
  foreach(lib m4face_face m4face_render m4face_deform m4face_drive ${m4face_cli_video} m4face_conformance m4face_speech m4face_interop)
    if(TARGET ${lib})
      target_link_libraries(m4face PRIVATE ${lib})
    endif()
  endforeach()
endif()
# Sanitizer builds: UBSan's vptr check makes code that calls player/video's classes refer to
# `typeinfo for video::AudioPlayer` (Mp4Writer, ...), which only libm4face_video.a's objects
# define; the program takes player/video through m4face_video_shim, so the linker would pull
# those objects in beside the shim's stand-ins and fail on the duplicate definitions. The
# files that use those classes (and player/speech's audio_io.cpp) go without the vptr
# check; the rest of UBSan stays on.
if(M4FACE_SANITIZE AND TARGET m4face_video_shim)
  set_source_files_properties(m4face/cmd_player_play.cpp m4face/cmd_player_render.cpp
    m4face/cmd_player_render_batch.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=vptr)
endif()
target_compile_definitions(m4face PRIVATE M4FACE_VERSION="${PROJECT_VERSION}")
m4face_target_options(m4face)
set_target_properties(m4face PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS m4face RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(M4FACE_PLAYER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/headgen/CMakeLists.txt)
  add_subdirectory(headgen)
endif()
