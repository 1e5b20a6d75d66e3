# tests/install: install BUILD_DIR into WORK_DIR/prefix, build the consumer project
# (SOURCE_DIR) against it with nothing but CMAKE_PREFIX_PATH / PKG_CONFIG_PATH, run it.
cmake_minimum_required(VERSION 3.22)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f lib/cmake/m4face/m4faceConfig.cmake lib/pkgconfig/m4face-codec.pc
          include/m4face/base/result.h include/m4face/codec/stream.h
          share/m4face/default_head/face.json bin/m4face lib/m4face/libm4face_video.so
          lib/m4face/libm4face_speech.so)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()

# The installed program opens its installed video module (player/video/module).
run(${prefix}/bin/m4face render ${SOURCE_DIR}/smile.fap --size 64x48 --quiet
    -o ${WORK_DIR}/installed.mp4)
if(NOT EXISTS ${WORK_DIR}/installed.mp4)
  message(FATAL_ERROR "the installed m4face wrote no ${WORK_DIR}/installed.mp4")
endif()

# Only the installed tree may be found: no package registry, no system m4face.
set(ENV{PKG_CONFIG_PATH} ${prefix}/lib/pkgconfig)
set(args -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=${BUILD_TYPE})
if(LAUNCHER)
  list(APPEND args -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
if(FLAGS)
  list(APPEND args "-DCMAKE_CXX_FLAGS=${FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${FLAGS}")
endif()
run(${CMAKE_COMMAND} ${args})
file(READ ${WORK_DIR}/build/CMakeCache.txt cache)
string(REGEX MATCH "m4face_DIR:PATH=[^\n]*" found "${cache}")
if(NOT found STREQUAL "m4face_DIR:PATH=${prefix}/lib/cmake/m4face")
  message(FATAL_ERROR "find_package(m4face) found the wrong tree: ${found}")
endif()
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)

set(png ${WORK_DIR}/consumer.png)
run(${WORK_DIR}/build/consumer ${SOURCE_DIR}/smile.fap ${png})
message(STATUS "${run_out}")
string(FIND "${run_out}" "head ${prefix}/share/m4face/default_head/face.json" at)
if(at LESS 0)
  message(FATAL_ERROR "the consumer did not use the installed default head")
endif()
string(FIND "${run_out}" "frames 3" at)
if(at LESS 0)
  message(FATAL_ERROR "the consumer did not decode the 3 frames")
endif()
file(SIZE ${png} size)
if(size LESS 2000)
  message(FATAL_ERROR "${png} is only ${size} bytes")
endif()

run(${WORK_DIR}/build/codec_consumer ${SOURCE_DIR}/smile.fap)
if(NOT run_out STREQUAL "frames 3\n")
  message(FATAL_ERROR "codec_consumer said: ${run_out}")
endif()
message(STATUS "installed, built and ran the consumer: ${png} (${size} bytes)")
