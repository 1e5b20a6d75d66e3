#!/usr/bin/env bash
# Runs the `m4face render` benchmark (tests/cli_player/bench_render_mp4.cpp): render only,
# encode only, the whole command and the PNG + ffmpeg workaround, at 640x480 and 1280x720,
# interleaved at random so that a noisy shared machine affects all of them alike; prints
# the medians, then the whole command's speed as a multiple of real time (25 fps stream)
# and of the workaround's. Usage: tools/bench_render.sh [build-dir] [extra benchmark flags]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
cmake --build "$build" --target bench_render_mp4 m4face m4face_default_head >/dev/null
out=$("$build/bench/bench_render_mp4" --benchmark_repetitions="${REPS:-5}" \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
  --benchmark_counters_tabular=true "$@" 2>&1 | grep -E 'Benchmark|median|---')
echo "$out"
echo "$out" | awk '
  /_median/ {
    fps = ""
    for (i = 1; i <= NF; ++i) if ($i ~ /\/s$/) fps = $i
    sub(/\/s$/, "", fps)
    if (fps ~ /k$/) { sub(/k$/, "", fps); fps *= 1000 }
    split($1, name, "/")
    rate[name[1] "/" name[2] "x" name[3]] = fps
  }
  END {
    n = split("640x480 1280x720", sizes, " ")
    for (j = 1; j <= n; ++j) {
      m = rate["BM_M4faceRender/" sizes[j]]
      p = rate["BM_PngFfmpeg/" sizes[j]]
      if (m == "") continue
      printf "m4face render %s: %.1f fps = %.2f x real time (25 fps stream)", sizes[j], m, m / 25
      if (p != "" && p > 0) printf ", %.2f x the PNG + ffmpeg workaround (%.1f fps)", m / p, p
      printf "\n"
    }
  }'
