#!/usr/bin/env bash
# Runs the `m4face render` benchmark (tests/cli_player/bench_render_mp4.cpp): render only,
# encode only, the whole command and the PNG + ffmpeg workaround, at 640x480 and 1280x720,
# interleaved at random so that a noisy shared machine affects all of them alike; prints
# the medians. Usage: tools/bench_render.sh [build-dir] [extra benchmark flags]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
cmake --build "$build" --target bench_render_mp4 m4face m4face_default_head >/dev/null
"$build/bench/bench_render_mp4" --benchmark_repetitions="${REPS:-5}" \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
  --benchmark_counters_tabular=true "$@" 2>&1 | grep -E 'Benchmark|median|---'
