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
