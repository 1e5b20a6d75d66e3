#!/bin/sh
# Size of a 400-frame animation of the default head as one glTF file (principal-component
# targets within the default 0.5 mm bound, and per-FAP targets) against the OBJ sequence
# `m4face export --all` writes. The animation: the Xface sample streams (25 fps) played
# one after the other, renumbered, cut at 400 frames (16 s).
# usage: tools/bench_gltf_size.sh [BUILD_DIR] [SHARED_DIR]      (prints a Markdown table)
set -eu
build=${1:-build}
shared=${2:-../shared}
cli=$build/bin/m4face
work=$(mktemp -d "${TMPDIR:-/tmp}/m4face-gltf-size.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM
fap=$work/xface400.fap
# Concatenate: skip each file's header and comments, renumber the data lines.
{
  echo "2.1 xface400 25 400"
  for f in anger joy fear disgust beg hate pride happy-for; do
    cat "$shared/samples/xface/$f.fap"
  done | awk 'BEGIN { n = 0; line = 0 }
    /^[ \t]*#/ || /^[ \t]*$/ { next }
    { sub(/\r$/, "") }
    NF == 4 && $1 ~ /^2\.[0-9]+$/ { next }                   # a file header
    { line++ }
    line % 2 == 1 { mask = $0; next }
    n < 400 { print mask; $1 = n; print; n++ }'
} > "$fap"
frames=$(grep -c . "$fap")
echo "input: $(( (frames - 1) / 2 )) frames" >&2
t0=$(date +%s.%N)
"$cli" export "$fap" --gltf "$work/pca.glb" 2> "$work/pca.log" || { cat "$work/pca.log" >&2; exit 1; }
t1=$(date +%s.%N)
"$cli" export "$fap" --gltf "$work/faps.glb" --gltf-targets 2> "$work/faps.log"
t2=$(date +%s.%N)
"$cli" export "$fap" --all -o "$work/obj" 2> "$work/obj.log"
t3=$(date +%s.%N)
size() { stat -c %s "$1"; }
calc() { awk "BEGIN { print $1 }"; }
objsize=$(du -sb "$work/obj" | cut -f1)
objcount=$(ls "$work/obj" | wc -l)
echo "| output | files | bytes | MB | vs OBJ | export s | report |"
echo "|---|---|---|---|---|---|---|"
printf "| OBJ sequence (--all) | %s | %s | %.1f | 1 | %.1f | |\n" "$objcount" "$objsize" \
  "$(calc "$objsize / 1048576")" "$(calc "$t3 - $t2")"
for k in pca faps; do
  s=$(size "$work/$k.glb")
  tt=$([ $k = pca ] && calc "$t1 - $t0" || calc "$t2 - $t1")
  printf "| glTF %s | 1 | %s | %.1f | 1/%.0f | %.1f | %s |\n" "$k" "$s" "$(calc "$s / 1048576")" \
    "$(calc "$objsize / $s")" "$tt" "$(sed -n 's/^m4face export: wrote [^:]*: //p' "$work/$k.log")"
done
