# Tests per module (tests/<module>/), each folder owning its CMakeLists.txt: unit tests,
# integration tests through the CLI, fuzz targets (m4face_fuzz) and benchmarks
# (m4face_benchmark). Tests that read ../shared skip when it is absent.
set(M4FACE_CLI $<TARGET_FILE:m4face>)
foreach(d fapu codec cli install)
  if(d STREQUAL "cli" AND NOT TARGET m4face)
    continue()  # a codec-only build without CLI11 has no command
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
if(M4FACE_PLAYER)
  foreach(d face render deform drive muscles video conformance speech interop cli_player)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
      add_subdirectory(${d})
    endif()
  endforeach()
endif()
