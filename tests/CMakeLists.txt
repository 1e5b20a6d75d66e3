# Tests per module (tests/<module>/), each folder owning its CMakeLists.txt: unit tests,
# integration tests through the CLI, fuzz targets (m4face_fuzz) and benchmarks
# (m4face_benchmark). Tests that read ../shared skip when it is absent.
set(M4FACE_CLI $<TARGET_FILE:m4face>)

# One allocation counter for every test that proves a loop allocates nothing: an object
# library (a static archive would drop the replaced operator new when nothing else in it is
# referenced); link it into the test and include "alloc_counter.h".
add_library(m4face_alloc_counter OBJECT alloc_counter/alloc_counter.cpp)
target_include_directories(m4face_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/alloc_counter)
m4face_target_options(m4face_alloc_counter)
m4face_test(test_alloc_counter SOURCES alloc_counter/test_alloc_counter.cpp
  DEPS m4face_alloc_counter)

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

# The fuzz replay driver itself: a crashing input saved, a leak traced to its input.
add_executable(fuzz_replay_selftest_replay fuzz_replay_selftest.cpp fuzz_replay_main.cpp)
m4face_target_options(fuzz_replay_selftest_replay)
set_target_properties(fuzz_replay_selftest_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/fuzz)
add_test(NAME fuzz_replay_driver
  COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:fuzz_replay_selftest_replay>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/fuzz_replay_driver -DLEAKS=${M4FACE_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_replay_check.cmake)
math(EXPR m4face_driver_timeout "60 * ${M4FACE_TIMEOUT_FACTOR}")
set_tests_properties(fuzz_replay_driver PROPERTIES TIMEOUT ${m4face_driver_timeout} LABELS fuzz)
