# conformance/: stream, bitstream and face conformance checks, and their reports
# (README "m4face check"; the check definitions are in conformance/README.md). Uses fapu/,
# codec/, player/face, player/deform and player/drive; never render or video: pictures in
# reports are made by the command from what this library says to show.
find_package(ZLIB REQUIRED)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
file(GLOB M4FACE_CONFORMANCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
m4face_library(m4face_conformance SOURCES ${M4FACE_CONFORMANCE_SOURCES}
  PUBLIC_DEPS m4face_codec m4face_fapu
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::NETTLE ZLIB::ZLIB)
# Frame hashes (hash.h): Nettle's md5 for MD5 (libavutil's av_md5 until the m4face program
# stopped loading FFmpeg at start: libavutil alone pulls in about 50 shared libraries), zlib's
# crc32 for CRC-32 (Debian 12's av_crc crashes with AV_CRC_32_IEEE_LE, the zlib polynomial's
# table).
if(TARGET m4face_drive AND TARGET m4face_deform AND TARGET m4face_face)
  target_link_libraries(m4face_conformance PUBLIC m4face_drive m4face_deform m4face_face)
endif()
