#!/usr/bin/env bash
# One-command setup for a fresh Debian 12 machine: installs every Debian package m4face
# needs, then configures and builds into ./build. Idempotent: packages already present are
# not reinstalled, and the build is incremental.
#
#   sudo tools/setup.sh            # or as root
#   M4FACE_WERROR=ON tools/setup.sh  # what CI does
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"

packages=(
  build-essential cmake ninja-build pkg-config
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev libeigen3-dev
  libopenmesh-dev libassimp-dev assimp-testmodels
  libosmesa6-dev libglfw3-dev libegl-dev libgl-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libswresample-dev
  libsdl2-dev
  libpng-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xauth ffmpeg xz-utils
  clang libclang-rt-14-dev clang-format
  zlib1g-dev
  chromium
  libespeak-ng-dev espeak-ng-data libpocketsphinx-dev libsphinxbase-dev pocketsphinx-en-us
  parallel libyuv-dev
  libstb-dev fonts-dejavu-core
  nettle-dev
)
# Node.js and npm for the npm test tools below: Debian's, unless the machine already has
# them (a Node.js from elsewhere bundles npm and conflicts with Debian's npm package).
if ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  $sudo apt-get -o DPkg::Lock::Timeout=600 update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=600 install -y \
    --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

# npm test tools (the Khronos glTF validator, three.js for the headless viewer), under the
# project from the committed lock file: tools/node/node_modules (not committed).
if [ ! -d tools/node/node_modules ] || [ tools/node/package-lock.json -nt tools/node/node_modules ]; then
  (cd tools/node && npm ci --no-audit --no-fund)
fi

build=${M4FACE_BUILD_DIR:-build}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE:-RelWithDebInfo} \
  -DM4FACE_WERROR=${M4FACE_WERROR:-OFF}
cmake --build "$build" -j "$(nproc)"
echo "setup: built into $build (run the tests with: ctest --test-dir $build)"
