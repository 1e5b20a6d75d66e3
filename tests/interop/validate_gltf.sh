#!/bin/sh
# CTest: exports sample streams as glTF (principal-component and per-FAP targets, stream
# rate and resampled) and runs the Khronos glTF validator on them; fails on any error.
# Skips (77) without the npm tools (tools/setup.sh installs them), node, a sample or the
# default head.
# usage: validate_gltf.sh M4FACE_CLI SOURCE_DIR SHARED_DIR OUT_DIR
set -u
cli=$1 src=$2 shared=$3 out=$4
command -v node >/dev/null 2>&1 || { echo "skip: no node"; exit 77; }
[ -d "$src/tools/node/node_modules/gltf-validator" ] || { echo "skip: run tools/setup.sh (npm ci in tools/node)"; exit 77; }
sample=$shared/samples/xface/anger.fap
sample2=$shared/samples/vreng/jag.fap
[ -f "$sample" ] && [ -f "$sample2" ] || { echo "skip: no samples in $shared"; exit 77; }
"$cli" face >/dev/null 2>&1 || { echo "skip: default head not built"; exit 77; }
mkdir -p "$out" || exit 1
set -e
"$cli" export "$sample" --gltf "$out/anger.glb"
"$cli" export "$sample" --gltf "$out/anger_faps.glb" --gltf-targets
"$cli" export "$sample2" --gltf "$out/jag12.glb" --fps 12
node "$src/tools/node/validate_gltf.mjs" "$out/anger.glb" "$out/anger_faps.glb" "$out/jag12.glb"
