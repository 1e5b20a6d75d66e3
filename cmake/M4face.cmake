# Project-wide helpers. Warnings and sanitizers are scoped to the project's own targets;
# the global CMAKE_CXX_FLAGS are never edited.

function(m4face_target_options target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wpedantic)
    if(M4FACE_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
    if(M4FACE_SANITIZE)
      target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
      target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    endif()
  endif()
endfunction()

# m4face_library(NAME m4face_codec SOURCES ... DEPS ...): a module library with its public
# header folder <dir>/include.
function(m4face_library name)
  cmake_parse_arguments(A "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  m4face_target_options(${name})
endfunction()

# m4face_test(NAME test_x SOURCES ... DEPS ... [LABELS ...] [ENV ...]): one GoogleTest
# executable, registered with CTest test by test.
function(m4face_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "SOURCES;DEPS;LABELS;ENV" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    M4FACE_SHARED_DIR="${M4FACE_SHARED_DIR}"
    M4FACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    M4FACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  m4face_target_options(${name})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(props TIMEOUT ${A_TIMEOUT})
  if(A_LABELS)
    list(APPEND props LABELS "${A_LABELS}")
  endif()
  if(A_ENV)
    list(APPEND props ENVIRONMENT "${A_ENV}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

# m4face_benchmark(NAME bench_x SOURCES ... DEPS ...): a Google Benchmark program (not a test).
function(m4face_benchmark name)
  if(NOT M4FACE_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    M4FACE_SHARED_DIR="${M4FACE_SHARED_DIR}"
    M4FACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    M4FACE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  m4face_target_options(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

# m4face_fuzz(NAME fuzz_x SOURCES ... DEPS ... CORPUS dir): a fuzz target defining
# LLVMFuzzerTestOneInput. Always builds <name>_replay (tests/fuzz_replay_main.cpp), which
# replays the seed corpus and a bounded number of random mutations of it as a CTest test;
# with M4FACE_FUZZ on clang, also builds the libFuzzer binary <name>.
function(m4face_fuzz name)
  cmake_parse_arguments(A "" "CORPUS" "SOURCES;DEPS" ${ARGN})
  add_executable(${name}_replay ${A_SOURCES} ${PROJECT_SOURCE_DIR}/tests/fuzz_replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE ${A_DEPS})
  m4face_target_options(${name}_replay)
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  if(M4FACE_TESTS)
    add_test(NAME ${name}_replay COMMAND ${name}_replay --mutations 2000 ${A_CORPUS})
    set_tests_properties(${name}_replay PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
  if(M4FACE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(${name} ${A_SOURCES})
    target_link_libraries(${name} PRIVATE ${A_DEPS})
    m4face_target_options(${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
    # .ci/run reads this to seed the libFuzzer run.
    file(WRITE ${PROJECT_BINARY_DIR}/fuzz/${name}.corpus "${A_CORPUS}")
  endif()
endfunction()
