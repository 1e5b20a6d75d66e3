# Project-wide helpers. Warnings and sanitizers are scoped to the project's own targets;
# the global CMAKE_CXX_FLAGS are never edited.

include(GNUInstallDirs)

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
      # Every executable reads the project's LeakSanitizer suppressions (cmake/lsan.supp).
      get_target_property(type ${target} TYPE)
      if(type STREQUAL "EXECUTABLE")
        target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp)
        set_source_files_properties(${PROJECT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp
          TARGET_DIRECTORY ${target} PROPERTIES COMPILE_DEFINITIONS
          M4FACE_LSAN_SUPPRESSIONS="${PROJECT_SOURCE_DIR}/cmake/lsan.supp")
        # Its dlclose replaces libc's for the libraries loaded later (dlopen) as well.
        target_link_options(${target} PRIVATE -Wl,--export-dynamic-symbol=dlclose)
      endif()
    endif()
  endif()
endfunction()

# m4face_library(NAME m4face_codec SOURCES ... DEPS ...): a module library with its public
# header folder <dir>/include. It is installed and exported as m4face::<name without
# m4face_> (m4face_install_module), and every public header is compiled on its own
# (m4face_header_check) when the tests are built.
function(m4face_library name)
  cmake_parse_arguments(A "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  m4face_target_options(${name})
  m4face_install_module(${name})
  m4face_header_check(${name})
endfunction()

# m4face_header_library(NAME m4face_base [DEPS ...]): a header-only module (<dir>/include),
# installed and checked like m4face_library's.
function(m4face_header_library name)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  add_library(${name} INTERFACE)
  target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_compile_features(${name} INTERFACE cxx_std_20)
  target_link_libraries(${name} INTERFACE ${A_DEPS})
  m4face_install_module(${name})
  m4face_header_check(${name})
endfunction()

# m4face_install_module(target): installs a module's library and its include/ folder, and
# adds it to the export set m4face-targets as m4face::<target without m4face_> (also an
# alias in the build tree, so that code reads the same in and out of the project).
# Modules under player/ also join the interface target m4face::player (top CMakeLists).
# cmake/m4faceConfig.cmake.in finds the third-party packages the modules link.
function(m4face_install_module target)
  string(REGEX REPLACE "^m4face_" "" short ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${short})
  add_library(m4face::${short} ALIAS ${target})
  install(TARGETS ${target} EXPORT m4face-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
            FILES_MATCHING PATTERN "*.h")
  endif()
  set_property(GLOBAL APPEND PROPERTY M4FACE_MODULES ${target})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  if(rel MATCHES "^player/")
    set_property(GLOBAL APPEND PROPERTY M4FACE_PLAYER_MODULES ${target})
  endif()
endfunction()

# m4face_header_check(target): one translation unit per public header of the target
# (<dir>/include/**/*.h), each including its header twice and nothing else, compiled
# against the target alone: a header that misses an include, or is not guarded, fails the
# build. An object library <target>_headers, built with the tests (M4FACE_TESTS).
# Not in the sanitizer build: whether a header compiles alone does not depend on the
# sanitizers, and the normal build checks it (63 compilations fewer there).
function(m4face_header_check target)
  if(NOT M4FACE_TESTS OR M4FACE_SANITIZE)
    return()
  endif()
  set(inc ${CMAKE_CURRENT_SOURCE_DIR}/include)
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS RELATIVE ${inc} ${inc}/*.h)
  if(NOT headers)
    return()
  endif()
  set(sources)
  foreach(h ${headers})
    string(MAKE_C_IDENTIFIER ${h} id)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
    file(GENERATE OUTPUT ${src} CONTENT "#include \"${h}\"\n#include \"${h}\"\n")
    list(APPEND sources ${src})
  endforeach()
  add_library(${target}_headers OBJECT ${sources})
  target_link_libraries(${target}_headers PRIVATE ${target})
  m4face_target_options(${target}_headers)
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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${A_TIMEOUT})
  # LABELS and ENV are set by a second CTest include file, run after gtest's (which sets
  # ${name}_TESTS to the discovered tests): gtest_discover_tests flattens its PROPERTIES
  # into one list of names and values, where a value that is itself a list ("cli;player",
  # two variables) came apart; LABELS "cli;player;gl" gave a property named "player", and
  # four labels swallowed the ENVIRONMENT that followed (SDL_AUDIODRIVER=dummy was lost).
  if(A_LABELS OR A_ENV)
    set(props "")
    if(A_LABELS)
      string(APPEND props " LABELS [==[${A_LABELS}]==]")
    endif()
    if(A_ENV)
      string(APPEND props " ENVIRONMENT [==[${A_ENV}]==]")
    endif()
    set(file ${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake)
    file(WRITE ${file} "if(${name}_TESTS)\n"
                       "  set_tests_properties(\${${name}_TESTS} PROPERTIES${props})\n"
                       "endif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
  endif()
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
