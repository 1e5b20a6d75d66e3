# A program outside the project that uses an installed m4face through find_package alone
# (tests/install runs it): decodes a .fap, drives the default head, renders one PNG. A
# second program uses only the codec, through pkg-config's m4face-codec.pc.
cmake_minimum_required(VERSION 3.22)
project(m4face_consumer LANGUAGES CXX)

find_package(m4face 0.1 REQUIRED)
if(NOT m4face_DEFAULT_HEAD_DIR)
  message(FATAL_ERROR "the installed m4face has no default head (m4face_DEFAULT_HEAD_DIR)")
endif()
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE m4face::player m4face::codec)
target_compile_definitions(consumer PRIVATE DEFAULT_HEAD_DIR="${m4face_DEFAULT_HEAD_DIR}")

find_package(PkgConfig REQUIRED)
pkg_check_modules(M4FACE_CODEC REQUIRED IMPORTED_TARGET m4face-codec)
add_executable(codec_consumer codec_consumer.cpp)
target_link_libraries(codec_consumer PRIVATE PkgConfig::M4FACE_CODEC)
