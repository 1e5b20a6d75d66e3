# codec/: FAP frames, the .fap text format and the binary FBA bitstream. Depends on fapu/ only.
file(GLOB M4FACE_CODEC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_codec SOURCES ${M4FACE_CODEC_SOURCES} PUBLIC_DEPS m4face_fapu)
