# The replay driver (tests/fuzz_replay_main.cpp) through fuzz_replay_selftest_replay:
#   cmake -DREPLAY=<binary> -DWORK=<dir> -DLEAKS=ON|OFF -P fuzz_replay_check.cmake
# A clean run exits 0 and leaves nothing behind; a crashing input is saved where the driver
# says; with LeakSanitizer (LEAKS=ON), a leak found after the last input is traced to the
# input that leaked, saved where the driver says, and every file the driver names exists.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/crashes)
set(ENV{M4FACE_FUZZ_CRASH_DIR} ${WORK}/crashes)

function(fail what)
  message(FATAL_ERROR "${what}\n--- stdout:\n${out}\n--- stderr:\n${err}")
endfunction()

# Every "saved in PATH" the driver prints names a file that exists and starts with `start`.
function(check_saved start)
  string(REGEX MATCHALL "saved in [^\n]+" said "${err}")
  if(NOT said)
    fail("the driver did not say where the input is saved")
  endif()
  foreach(s ${said})
    string(REGEX REPLACE "^saved in " "" path "${s}")
    if(NOT EXISTS "${path}")
      fail("the driver names ${path}, which does not exist")
    endif()
    file(READ "${path}" content)
    if(NOT content MATCHES "^${start}")
      fail("${path} holds '${content}', not the input that starts with '${start}'")
    endif()
  endforeach()
endfunction()

function(replay corpus)
  execute_process(COMMAND ${REPLAY} --mutations 0 ${corpus}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  set(rc ${rc} PARENT_SCOPE)
  set(out "${o}" PARENT_SCOPE)
  set(err "${e}" PARENT_SCOPE)
endfunction()

# Clean: exit 0, nothing left in the crash folder.
file(WRITE ${WORK}/clean/a "nothing")
file(WRITE ${WORK}/clean/b "nothing either")
replay(${WORK}/clean)
if(NOT rc EQUAL 0)
  fail("a clean replay exited ${rc}")
endif()
file(GLOB left ${WORK}/crashes/*)
if(left)
  fail("a clean replay left ${left}")
endif()

# A crash: the input is saved, and the driver says where.
file(WRITE ${WORK}/crash/a "nothing")
file(WRITE ${WORK}/crash/b "crash here")
file(WRITE ${WORK}/crash/c "nothing")
replay(${WORK}/crash)
if(rc EQUAL 0)
  fail("a crashing input did not fail the replay")
endif()
check_saved("crash here")

if(LEAKS)
  # A leak (seen only when the process ends): the second input of three leaks. The driver
  # must name the input that leaked (saved), never a file it has removed.
  file(REMOVE_RECURSE ${WORK}/crashes)
  file(MAKE_DIRECTORY ${WORK}/crashes)
  file(WRITE ${WORK}/leak/a "nothing")
  file(WRITE ${WORK}/leak/b "leak here")
  file(WRITE ${WORK}/leak/c "nothing")
  replay(${WORK}/leak)
  if(rc EQUAL 0)
    fail("a leaking input did not fail the replay")
  endif()
  if(NOT err MATCHES "corpus input 2 leaked")
    fail("the driver did not name the leaking input (corpus input 2)")
  endif()
  check_saved("leak here")
endif()
