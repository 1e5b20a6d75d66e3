#!/usr/bin/env bash
# Start-up of the m4face program (issue 18: a one-frame render, whole command, under
# 0.15 s), measured side by side in one run: for each program given (this build's, and
# optionally others, e.g. a copy of main's), RUNS runs each of
#   m4face --version
#   m4face info one.fap
#   m4face render one.fap -o out.mp4 --quiet          (one frame, 640x480, no audio)
# interleaved (program A, B, A, B, ...) so that a busy machine affects them alike, then the
# medians of the wall times, and the medians of every M4FACE_TIMINGS=1 phase of the render
# (README "Timings"). The load average is printed before and after: figures taken with a
# load above the 2 cores mean little.
# Usage: tools/bench_startup.sh [build-dir] [other-m4face ...]
#   RUNS=15 (runs of each command per program), PHASES=1 (0: wall times only).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
programs=("$build/bin/m4face" "$@")
runs=${RUNS:-15}
cmake --build "$build" --target m4face m4face_default_head >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
{
  echo "2.1 one 25 1"
  for i in $(seq 1 68); do printf '%s' "$([ "$i" = 3 ] && echo 1 || echo 0)"; [ "$i" -lt 68 ] && printf ' '; done
  echo
  echo "0 300"
} >"$tmp/one.fap"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg) ($(nproc) cores)"
python3 - "$tmp" "$runs" "${PHASES:-1}" "${programs[@]}" <<'EOF'
import os, re, resource, statistics, subprocess, sys, time
tmp, runs, phases, programs = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4:]
one = os.path.join(tmp, "one.fap")
commands = {
    "--version": ["--version"],
    "info one.fap": ["info", one],
    "render one.fap (1 frame)": ["render", one, "-o", os.path.join(tmp, "out.mp4"), "--quiet"],
}
walls = {(p, c): [] for p in programs for c in commands}
cpus = {(p, c): [] for p in programs for c in commands}
phase_ms = {p: {} for p in programs}
env_t = dict(os.environ, M4FACE_TIMINGS="1")
line = re.compile(r"timing: (.*?)\s+([0-9.]+) ms(?:, CPU\s+([0-9.]+) ms)?.*?(?:at ([0-9.]+) ms\))?$")
for _ in range(runs):
    for c, args in commands.items():
        for p in programs:
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            r = subprocess.run([p] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            walls[(p, c)].append(1000 * (time.perf_counter() - t))
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus[(p, c)].append(1000 * (r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime))
            if r.returncode != 0:
                sys.exit(f"{p} {' '.join(args)} failed: {r.stderr.decode()}")
    if phases:
        for p in programs:
            r = subprocess.run([p] + commands["render one.fap (1 frame)"], env=env_t,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            for l in r.stderr.splitlines():
                m = line.search(l)
                if m and "this process used" not in l and "thread " not in m.group(1):
                    phase_ms[p].setdefault(m.group(1).strip(), []).append(
                        (float(m.group(2)), float(m.group(4) or "nan"), float(m.group(3) or "nan")))
med = statistics.median
width = max(len(c) for c in commands)
print(f"median wall of {runs} runs, ms (the whole process, start to exit):")
print(" " * (width + 2) + "".join(f"{os.path.relpath(p):>28}" for p in programs))
for c in commands:
    print(f"  {c:<{width}}" + "".join(f"{med(walls[(p, c)]):>28.1f}" for p in programs))
print(f"median CPU (user + sys, all threads) of the same runs, ms: what a quiet machine's"
      " cores would have to do")
for c in commands:
    print(f"  {c:<{width}}" + "".join(f"{med(cpus[(p, c)]):>28.1f}" for p in programs))
goal = [med(walls[(p, "render one.fap (1 frame)")]) for p in programs]
print("  one-frame render goal 150 ms: " +
      ", ".join(f"{os.path.relpath(p)} {'met' if g < 150 else 'not met'}" for p, g in zip(programs, goal)))
if phases:
    print(f"\nM4FACE_TIMINGS=1 render one.fap: median of each phase over {runs} runs, ms"
          " (wall, where it ends from the start of main, and the\n"
          "thread's CPU in it, the steadier figure on a busy machine; 'another thread' phases"
          " overlap the main thread's; 'before main' is CPU):")
    names = []
    for p in programs:
        for n in phase_ms[p]:
            if n not in names:
                names.append(n)
    w = max(len(n) for n in names)
    print(" " * (w + 2) + "".join(f"{os.path.relpath(p):>40}" for p in programs))
    for n in names:
        def cell(v):
            if not v:
                return f"{'-':>40}"
            ms, end = med([a for a, _, _ in v]), med([b for _, b, _ in v])
            cpu = med([c for _, _, c in v])
            return (f"{ms:>14.1f}" + (f" (at {end:6.1f})" if end == end else " " * 12) +
                    (f" CPU {cpu:6.1f}" if cpu == cpu else " " * 11))
        cells = "".join(cell(phase_ms[p].get(n)) for p in programs)
        print(f"  {n:<{w}}{cells}")
EOF
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
