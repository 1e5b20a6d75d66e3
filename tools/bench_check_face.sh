#!/usr/bin/env bash
# Speed of `m4face check --face` (issue 13: the default head under 15 s on 2 cores, a
# 100k-vertex face under 60 s), the whole command, cold (a fresh, empty coefficient cache
# for every run: XDG_CACHE_HOME in a new folder), measured side by side in one run: for
# each program given (this build's, and optionally others, e.g. main's), RUNS runs each of
#   m4face check --face default --json --quiet
#   m4face check --face DIR/dense/face.json --json --quiet   (write_check_faces: the
#                                     procedural head's skin subdivided 3 times, 108,665
#                                     vertices; bench_face_check's BM_CheckDense100k)
# interleaved (program A, B, A, B, ...) so that a busy machine affects them alike, then the
# medians of the wall times and of the CPU (user + sys of all threads), and whether each
# program's verdicts (every check's id, item, value and pass) are the same as the first's.
# The load average is printed before and after: with a load above the 2 cores the wall
# times mean little, the CPU times still do. With M4FACE_TIMINGS=1 in the environment,
# the first program's last run of each face prints where the time went (README "Timings").
# Usage: tools/bench_check_face.sh [build-dir] [other-m4face ...]
#   RUNS=3 (runs per face per program), FACES="default dense" (which faces).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
programs=("$build/bin/m4face" "$@")
runs=${RUNS:-3}
faces=${FACES:-"default dense"}
cmake --build "$build" --target m4face m4face_default_head >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ " $faces " == *" dense "* ]]; then
  if ! cmake --build "$build" --target write_check_faces >/dev/null 2>&1; then
    echo "bench_check_face: the dense face needs write_check_faces: configure with -DM4FACE_BENCHMARKS=ON" >&2
    exit 1
  fi
  "$build/bench/write_check_faces" "$tmp/faces" >/dev/null
fi
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
python3 - "$tmp" "$runs" "$faces" "${programs[@]}" <<'EOF'
import json, os, resource, statistics, subprocess, sys, tempfile, time
tmp, runs, faces, programs = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4:]
paths = {"default": "default", "dense": os.path.join(tmp, "faces", "dense", "face.json")}
goals = {"default": 15, "dense": 60}
walls = {(p, f): [] for p in programs for f in faces}
cpus = {(p, f): [] for p in programs for f in faces}
verdicts = {}
timings = os.environ.get("M4FACE_TIMINGS", "") not in ("", "0")
for run in range(runs):
    for f in faces:
        for p in programs:
            cache = tempfile.mkdtemp(dir=tmp)
            env = dict(os.environ, XDG_CACHE_HOME=cache)
            if not (timings and p == programs[0] and run == runs - 1):
                env.pop("M4FACE_TIMINGS", None)
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            r = subprocess.run([p, "check", "--face", paths[f], "--json", "--quiet"], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            walls[(p, f)].append(time.perf_counter() - t)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus[(p, f)].append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
            subprocess.run(["rm", "-rf", cache])
            if r.returncode not in (0, 1):
                sys.exit(f"{p} check --face {f} failed ({r.returncode}): {r.stderr}")
            if "timings:" in r.stderr:
                sys.stderr.write(f"{os.path.relpath(p)} check --face {f}:\n" + "".join(
                    l + "\n" for l in r.stderr.splitlines() if "timings:" in l))
            checks = json.loads(r.stdout)["checks"]
            # face.load's item is the face's path (the default head's is the build's).
            verdicts.setdefault((p, f), [(c.get("id"), c.get("id") == "face.load" or c.get("item"),
                                          c.get("value"), c.get("pass"), c.get("measured"))
                                         for c in checks])
med = statistics.median
names = [os.path.relpath(p) for p in programs]
col = max(28, max(len(n) for n in names) + 2)
print(f"median of {runs} cold runs, seconds (the whole command, a fresh coefficient cache each):")
print(" " * 26 + "".join(f"{n:>{col}}" for n in names))
for f in faces:
    print(f"  {f + ' wall':<24}" + "".join(f"{med(walls[(p, f)]):>{col}.1f}" for p in programs))
    print(f"  {f + ' CPU':<24}" + "".join(f"{med(cpus[(p, f)]):>{col}.1f}" for p in programs))
for f in faces:
    print(f"  {f} goal {goals[f]} s wall: " + ", ".join(
        f"{n} {'met' if med(walls[(p, f)]) < goals[f] else 'not met'}" for p, n in zip(programs, names)))
    for p, n in zip(programs[1:], names[1:]):
        a, b = verdicts[(programs[0], f)], verdicts[(p, f)]
        same = len(a) == len(b) and all(x[:4] == y[:4] for x, y in zip(a, b))
        worst, what = 0.0, ""
        for x, y in zip(a, b):
            if isinstance(x[4], (int, float)) and isinstance(y[4], (int, float)) and x[4] != y[4]:
                d = abs(x[4] - y[4]) / max(abs(x[4]), abs(y[4]))
                if d > worst:
                    worst, what = d, f" ({x[0]} {x[1]} at {x[2]}: {x[4]:.6g} vs {y[4]:.6g})"
        print(f"  {f}: {n}'s verdicts {'are the same as' if same else 'DIFFER from'} {names[0]}'s;"
              f" measured values differ by at most {worst:.3g} relative{what}")
EOF
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
