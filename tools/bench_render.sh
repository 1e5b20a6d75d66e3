#!/usr/bin/env bash
# Runs the `m4face render` benchmark (tests/cli_player/bench_render_mp4.cpp), interleaved at
# random so that a noisy shared machine affects all of them alike, and prints the medians,
# then the figures of issue 18 at 640x480 and 1280x720:
#   - the whole command (400-frame 25 fps stream with its audio, start to exit) in fps, as a
#     multiple of real time and as a ratio to the encoder alone (colour conversion + x264,
#     same size and preset, measured in the same run: the ratio means the same on a busy
#     machine; 1.0 would be the encoder's own speed);
#   - the start-up: the whole command on a one-frame stream, and the library loading alone;
#   - where a frame's time goes on the GL thread (BM_RenderStages: thread CPU ms; the same
#     without back-face culling and without the reordering for vertex reuse; with
#     FILTER including BM_RenderStagesBackground, the same with one full-frame pass more:
#     what a colour conversion on the GL side would cost at least);
#   - with FILTER=Batch: 50 short streams, one process each against one batch process;
#   - with FILTER=RasterFloor: the GL thread's raster time per frame with our shading, our
#     depth test, our blending or one part at a time taken away (BM_RasterFloor_*: a
#     bench-only interposer on the renderer's GL calls), down to an empty frame (clear +
#     readback): how much of the raster time is ours and how much llvmpipe's own;
#   - each figure against its goal (issue 18: 640x480 >= 200 fps, 1280x720 >= 112 fps,
#     start-up < 150 ms);
#   - then (TIMINGS=3, 0 to skip) the same commands run with M4FACE_TIMINGS=1, that many
#     times each, and the phases of the run of median length: where the start-up goes, and
#     over the frame loop the CPU of each thread and how idle the cores were.
#   - with BEFORE=PATH (another m4face, e.g. a copy of main's build/bin/m4face with its
#     lib/m4face beside it), that program's whole command and start-up too, interleaved with
#     this build's in the same run, and this build's figures as multiples of its.
# Usage: tools/bench_render.sh [build-dir] [extra benchmark flags]
#   REPS=5 (repetitions), FILTER=regex (default: the benchmarks above; '.' for all,
#   including the PNG + ffmpeg workaround and the multisampling cost), BEFORE=PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
filter=${FILTER:-'BM_(EncodeOnly|M4faceRender|M4faceRenderBefore|Startup|StartupBefore|StartupLibraries|RenderStages|RenderStagesNoCull|RenderStagesNoReuse)(/|$)'}
cmake --build "$build" --target bench_render_mp4 m4face m4face_default_head >/dev/null
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
out=$(M4FACE_BENCH_BEFORE="${BEFORE:-}" "$build/bench/bench_render_mp4" --benchmark_repetitions="${REPS:-5}" \
  --benchmark_filter="$filter" \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
  --benchmark_counters_tabular=true "$@" 2>&1 | grep -E 'Benchmark|median|---' || true)
echo "$out"
echo "$out" | awk '
  function num(v) {
    sub(/\/s$/, "", v)
    if (v ~ /k$/) { sub(/k$/, "", v); v *= 1000 }
    return v + 0
  }
  /^-+$/ { next }
  /^Benchmark/ { ncol = NF; for (i = 1; i <= NF; ++i) col[i] = $i; next }
  /_median/ {
    split($1, name, "/")
    key = name[1] "/" name[2] "x" name[3]
    # The items_per_second column ends in /s; the counters follow Time, CPU, Iterations.
    for (i = 1; i <= NF; ++i) if ($i ~ /\/s$/) rate[key] = num($i)
    # Counter columns: the header names the last (ncol - 4) fields (after name, time, cpu, iterations).
    first = NF - (ncol - 4) + 1
    for (i = first; i <= NF; ++i) val[key, col[i - NF + ncol]] = $i
    wall[key] = $2
  }
  END {
    n = split("640x480 1280x720", sizes, " ")
    for (j = 1; j <= n; ++j) {
      s = sizes[j]
      m = rate["BM_M4faceRender/" s]; e = rate["BM_EncodeOnly/" s]
      if (m != "") {
        printf "m4face render %s (400 frames + audio, whole command): %.1f fps = %.2f x real time", s, m, m / 25
        if (e != "" && e > 0) printf " = %.2f x the encoder alone (%.1f fps)", m / e, e
        printf "\n"
      }
      b = rate["BM_M4faceRenderBefore/" s]
      if (m != "" && b != "" && b > 0) {
        printf "  before (BEFORE): %.1f fps = %.2f x real time", b, b / 25
        if (e != "" && e > 0) printf " = %.2f x the encoder alone", b / e
        printf "; now %.2f x as fast\n", m / b
      }
      p = rate["BM_PngFfmpeg/" s]
      if (m != "" && p != "" && p > 0) printf "  %.2f x the PNG + ffmpeg workaround (%.1f fps)\n", m / p, p
      goal = 112
      if (s == "640x480") goal = 200
      if (m != "" && m >= goal) printf "  goal %d fps: met\n", goal
      if (m != "" && m < goal) printf "  goal %d fps: not met (%.0f%% of it)\n", goal, 100 * m / goal
      u = rate["BM_Startup/" s]
      if (u != "" && u > 0) {
        printf "start-up %s (one-frame render, whole command): %.0f ms", s, 1000 / u
        if (e != "" && e > 0) printf " = %.1f encoder frame times", e / u
        if (1000 / u < 150) printf "; goal 150 ms: met\n"; else printf "; goal 150 ms: not met\n"
      }
      ub = rate["BM_StartupBefore/" s]
      if (u != "" && ub != "" && ub > 0) printf "  before (BEFORE): %.0f ms\n", 1000 / ub
      split("BM_RenderStages BM_RenderStagesNoCull BM_RenderStagesNoReuse BM_RenderStagesBackground", kinds, " ")
      split("| (no culling)| (no reordering for vertex reuse)| (a picture behind the face: one full-frame pass more)", labels, "|")
      for (q = 1; q <= 4; ++q) {
        k = kinds[q] "/" s
        if (rate[k] != "")
          printf "GL thread CPU per frame %s%s: drive %s ms, draw submit %s ms, raster %s ms, readback copy %s ms; vertex shader runs %s\n", s, labels[q], val[k, "drive_ms"], val[k, "submit_ms"], val[k, "raster_ms"], val[k, "copy_ms"], val[k, "vs_runs"]
      }
    }
    for (j = 1; j <= n; ++j) {
      s = sizes[j]
      r0 = val["BM_RasterFloor_ours/" s, "raster_ms"]
      if (r0 == "") continue
      printf "raster floor %s (GL thread CPU ms per frame: raster = rasterising + shading + readback copy; submit = upload + vertex work):\n", s
      split("ours flat_fs no_depth no_blend no_skin no_hair no_eyes no_mouth no_brows empty flat_empty_z", fv, " ")
      for (q = 1; q <= 11; ++q) {
        k = "BM_RasterFloor_" fv[q] "/" s
        if (val[k, "raster_ms"] == "") continue
        printf "  %-13s raster %5.2f ms (%+6.2f against ours), submit %5.2f ms, copy %5.2f ms\n", fv[q], val[k, "raster_ms"], val[k, "raster_ms"] - r0, val[k, "submit_ms"], val[k, "copy_ms"]
      }
    }
    one = rate["BM_Batch50/batchx"]; bat = ""
    for (k in rate) { if (k ~ /^BM_Batch50\/batch:0/) one = rate[k]; if (k ~ /^BM_Batch50\/batch:1/) bat = rate[k] }
    if (one != "" && bat != "" && one > 0)
      printf "50 short streams (10 frames, 640x480): one process each %.1f s, one batch process %.1f s (%.2f x faster)\n", 50 / one, 50 / bat, bat / one
    l = rate["BM_StartupLibraries/"]
    if (l == "") for (k in rate) if (k ~ /^BM_StartupLibraries/) l = rate[k]
    if (l != "" && l > 0) printf "library loading (m4face --version, whole process): %.0f ms\n", 1000 / l
  }'
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

# The phases of the same commands, from M4FACE_TIMINGS=1 (the run of median length of
# TIMINGS runs each).
runs=${TIMINGS:-3}
[ "$runs" -gt 0 ] || exit 0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/bench/bench_render_mp4" --write-inputs="$tmp"
for size in 640x480 1280x720; do
  for stream in one talk; do
    tail=()
    [ "$stream" = one ] && tail=(--audio-tail cut)
    for ((i = 0; i < runs; ++i)); do
      t0=$(date +%s%N)
      M4FACE_TIMINGS=1 "$build/bin/m4face" render "$tmp/$stream.fap" --audio "$tmp/talk.wav" \
        "${tail[@]}" --quiet --size "$size" -o "$tmp/out.mp4" 2>"$tmp/timing.$i"
      echo "$(( ($(date +%s%N) - t0) / 1000000 )) $i" >>"$tmp/walls"
    done
    median=$(sort -n "$tmp/walls" | sed -n "$(( (runs + 1) / 2 ))p")
    rm -f "$tmp/walls"
    echo "M4FACE_TIMINGS=1 m4face render ${stream}.fap --audio talk.wav ${tail[*]} --size $size" \
      "(the median of $runs runs: ${median% *} ms):"
    sed 's/^m4face render: timing: /  /' "$tmp/timing.${median#* }"
  done
done
