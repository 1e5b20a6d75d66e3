#!/usr/bin/env bash
# The one test command: runs the whole CTest suite of ./build (window tests under
# xvfb-run when there is no display). Exits non-zero when any test fails.
# Xvfb runs with -noreset: by default an X server resets when its last client disconnects,
# and a window test connecting during that reset fails ("cannot open the X display"; seen
# once in the sanitizer suite, Window.QueuesResizeAndCloseRequests beside another window
# test, passing on every rerun).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${M4FACE_BUILD_DIR:-build}
run=()
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
  run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
fi
"${run[@]}" ctest --test-dir "$build" --output-on-failure -j "$(nproc)" "$@"
