#!/bin/sh
# rebsim.generate(duration=600) from Python against the same generation job in C, in memory, in one
# run (bench_genjob_memory): 15 rounds, each one C process (a 1 s warm-up, then the timed run) and
# one Python call, both warm; the best of each side. Target: Python within 1.2x of C in CPU time
# (wall time is printed too; on a shared machine it varies with the load).
# usage: sh bench/bench_python.sh BUILD/rebsim   (the benchmarks built: make bench)
# SPDX-License-Identifier: GPL-3.0-or-later
set -eu
REB=${1:-build/rebsim}
B=$(dirname "$REB")
here=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
[ -x "$B/bench_genjob_memory" ] || { echo "bench_python: $B/bench_genjob_memory not built (make bench)"; exit 1; }
REBSIM_LIBRARY="$B/librebsim.so" PYTHONPATH="$here/../python" "$PY" - "$B/bench_genjob_memory" <<'PYEOF'
import subprocess, sys, time
import rebsim
exe = sys.argv[1]
D, ROUNDS = 600.0, 15
rebsim.generate(duration=1.0)  # warm-up: first FFTW plan, imports
c, c_cpu, py, py_cpu = [], [], [], []
for rep in range(ROUNDS):
    out = subprocess.run([exe, str(D), "1"], capture_output=True, text=True, check=True).stdout.split()
    c.append(float(out[out.index("best_s") + 1]))
    c_cpu.append(float(out[out.index("cpu_s") + 1]))
    t0, p0 = time.perf_counter(), time.process_time()
    g = rebsim.generate(duration=D)
    py.append(time.perf_counter() - t0)
    py_cpu.append(time.process_time() - p0)
    n, imp = len(g), len(g.impacts)
    del g
print(f"rebsim.generate(duration={D:g}): {n} samples, {imp} impacts; best of {ROUNDS} rounds: Python {min(py):.3f} s "
      f"(CPU {min(py_cpu):.3f} s), C {min(c):.3f} s (CPU {min(c_cpu):.3f} s; bench_genjob_memory, the same job)")
r, rc = min(py_cpu) / min(c_cpu), min(py) / min(c)
print(f"ratio Python / C = {r:.3f} in CPU time, {rc:.3f} in wall time (target <= 1.2: "
      f"{'met' if r <= 1.2 else 'NOT met'}; wall time varies with the load of the machine)")
PYEOF
