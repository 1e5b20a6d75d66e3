#!/usr/bin/env bash
# The one test command: runs the whole CTest suite of ./build (window tests under
# xvfb-run when there is no display). Exits non-zero when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${M4FACE_BUILD_DIR:-build}
run=()
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
  run=(xvfb-run -a -s "-screen 0 1280x1024x24")
fi
"${run[@]}" ctest --test-dir "$build" --output-on-failure -j "$(nproc)" "$@"
