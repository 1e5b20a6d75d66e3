#!/usr/bin/env bash
# Formats the project's C++ with the committed .clang-format (clang-format 14, Debian 12's).
#   tools/format.sh          rewrite every tracked .h/.cpp in place
#   tools/format.sh --check  change nothing; list the files that differ and exit 1 if any
#   tools/format.sh FILE...  format only those files
# Tables laid out by hand are fenced with "// clang-format off" / "// clang-format on".
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=$(command -v clang-format-14 || command -v clang-format || true)
[ -n "$fmt" ] || { echo "format: clang-format is not installed (apt-get install clang-format)" >&2; exit 2; }
check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  shift
fi
if [ $# -gt 0 ]; then
  files=("$@")
else
  mapfile -t files < <(git ls-files '*.h' '*.hpp' '*.cpp' '*.cc' '*.c')
fi
if [ $check = 0 ]; then
  printf '%s\0' "${files[@]}" | xargs -0 -P "$(nproc)" -n 16 "$fmt" -i
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "format: $f differs from .clang-format (run tools/format.sh $f)" >&2
    bad=$((bad + 1))
  fi
done
[ $bad = 0 ] || { echo "format: $bad of ${#files[@]} files differ" >&2; exit 1; }
echo "format: ${#files[@]} files match .clang-format"
