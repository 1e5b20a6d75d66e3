# player/speech/: talking heads from text and from recorded speech. espeak-ng speaks text
# with phoneme timing, PocketSphinx finds phonemes in recordings; a phoneme -> viseme table
# and a coarticulation model turn either into a FAP stream. espeak-ng and PocketSphinx stay
# private to this module.
pkg_check_modules(ESPEAK_NG REQUIRED IMPORTED_TARGET espeak-ng)
# Not an imported target: Debian's sphinxbase.pc names /usr/include/sphinxbase, which does
# not exist (the headers are in the multiarch folder), and CMake rejects such a target.
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx sphinxbase)
set(M4FACE_POCKETSPHINX_INCLUDES "")
foreach(d ${POCKETSPHINX_INCLUDE_DIRS})
  if(EXISTS ${d})
    list(APPEND M4FACE_POCKETSPHINX_INCLUDES ${d})
  endif()
endforeach()
pkg_get_variable(M4FACE_POCKETSPHINX_MODELDIR pocketsphinx modeldir)
file(GLOB M4FACE_SPEECH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_speech
  SOURCES ${M4FACE_SPEECH_SOURCES}
  PUBLIC_DEPS m4face_drive m4face_codec m4face_fapu
  PRIVATE_DEPS m4face_video
  PkgConfig::ESPEAK_NG ${POCKETSPHINX_LINK_LIBRARIES})
target_include_directories(m4face_speech SYSTEM PRIVATE ${M4FACE_POCKETSPHINX_INCLUDES})
target_compile_definitions(m4face_speech PRIVATE
  M4FACE_POCKETSPHINX_MODEL="${M4FACE_POCKETSPHINX_MODELDIR}/en-us")
# Sanitizer builds: no vptr check in the one file that uses player/video's classes (see
# tools/CMakeLists.txt: the m4face program would not link).
if(M4FACE_SANITIZE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/audio_io.cpp PROPERTIES
    COMPILE_OPTIONS -fno-sanitize=vptr)
endif()

# The parts that need espeak-ng and PocketSphinx as a module the m4face program opens with
# dlopen when a command speaks or listens (module/module_api.h; the same scheme as
# player/video/module/README.md): libm4face_speech.so and m4face_speech_shim, the program's
# stand-ins. Programs linking m4face::speech are unaffected.
if(TARGET m4face_video_shim)
  add_library(m4face_speech_module MODULE module/module_entry.cpp src/espeak_synth.cpp
              src/recognizer.cpp src/phoneme_visemes.cpp)
  target_include_directories(m4face_speech_module PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_include_directories(m4face_speech_module SYSTEM PRIVATE ${M4FACE_POCKETSPHINX_INCLUDES})
  target_link_libraries(m4face_speech_module PRIVATE m4face_fapu PkgConfig::ESPEAK_NG
                        ${POCKETSPHINX_LINK_LIBRARIES})
  target_compile_definitions(m4face_speech_module PRIVATE M4FACE_VERSION="${PROJECT_VERSION}"
    M4FACE_POCKETSPHINX_MODEL="${M4FACE_POCKETSPHINX_MODELDIR}/en-us")
  target_link_options(m4face_speech_module PRIVATE
    LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/module/module.map
    LINKER:--exclude-libs,ALL LINKER:-Bsymbolic LINKER:--as-needed
    # Every symbol resolved at link time, except in sanitizer builds (whose runtime may be
    # the program's alone).
    $<$<NOT:$<BOOL:${M4FACE_SANITIZE}>>:LINKER:--no-undefined>)
  set_property(TARGET m4face_speech_module APPEND PROPERTY LINK_DEPENDS
               ${CMAKE_CURRENT_SOURCE_DIR}/module/module.map)
  m4face_target_options(m4face_speech_module)
  set_target_properties(m4face_speech_module PROPERTIES
    OUTPUT_NAME m4face_speech PREFIX lib
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin/${M4FACE_MODULE_RELDIR})
  install(TARGETS m4face_speech_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/m4face)

  add_library(m4face_speech_shim OBJECT module/module_shim.cpp)
  target_link_libraries(m4face_speech_shim PUBLIC m4face_video_shim)
  target_include_directories(m4face_speech_shim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_definitions(m4face_speech_shim PRIVATE M4FACE_VERSION="${PROJECT_VERSION}"
    M4FACE_SPEECH_MODULE_FILE="libm4face_speech.so")
  m4face_target_options(m4face_speech_shim)
endif()
