#!/bin/sh
# The acceptance benchmark of `rebsim analyze` (issue 9): the WHOLE process with the default output
# (results.h5 + summary.json) on generated records of the paper's reference case (60 s and 10 min by
# default), against two references measured in the same run:
#   - the raw FFTW transforms of the lengths the chain planned (summary.json "transforms"): one r2c
#     and one c2r plan per length, executed as often as the chain transforms it (bench_fft_raw);
#   - the same chain written with numpy/scipy (bench/analysis_numpy.py, Debian's python3-numpy,
#     python3-scipy, python3-h5py via /usr/bin/python3), also a whole process writing its HDF5 file.
# Each is the best of three runs (the machine is shared: the best is the least disturbed); peak RSS
# from GNU time. Ratios: analyze / raw FFTW (target <= 1.5), numpy / analyze (target >= 10).
# And the floor of any program that writes the same results on this machine, also measured here:
# writing as many bytes as results.h5 + summary.json into a fresh file (dd, 8 MiB blocks, the
# faster of through the page cache - whose first touch costs this VM some 2 us per 4 KiB page - and
# O_DIRECT, as rebsim writes results.h5's large datasets), the process start
# (`rebsim --version`) and the raw FFTW executions alone (no plans) spread over the cores; numpy /
# that floor bounds the ratio any implementation of the chain could reach here.
# Not a test. usage: sh bench/bench_analyze.sh BUILD/rebsim [seconds ...]
# SPDX-License-Identifier: GPL-3.0-or-later
set -eu
cli="$1"
shift
durations="${*:-60 600}"
here=$(cd "$(dirname "$0")" && pwd)
raw="$(dirname "$cli")/bench_fft_raw"
PY=/usr/bin/python3
TIME=/usr/bin/time
[ -x "$raw" ] || { echo "bench_analyze: $raw missing (cmake --build BUILD --target benchmarks)"; exit 1; }
[ -x "$TIME" ] || { echo "bench_analyze: GNU time (/usr/bin/time) missing"; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bench_analyze.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
"$cli" pulse builtin -o "$tmp/pulse.wav" >/dev/null

# best W U S M of three runs of a command: wall, user, system seconds, peak RSS in KiB
best3() {
    best=""
    for i in 1 2 3; do
        "$TIME" -f "%e %U %S %M" -o "$tmp/t" "$@" >"$tmp/out" 2>"$tmp/err" || { cat "$tmp/err"; return 1; }
        line=$(tail -1 "$tmp/t")
        if [ -z "$best" ] || [ "$(echo "$line $best" | awk '{print ($1 < $5)}')" = 1 ]; then best="$line"; fi
    done
    echo "$best"
}

for d in $durations; do
    g="$tmp/g$d"
    "$cli" generate --duration "$d" -o "$g" --quiet
    set -- $(best3 "$cli" analyze "$g" -o "$tmp/a$d" --quiet)
    aw=$1 au=$2 as=$3 am=$4
    n=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["samples"])' "$tmp/a$d/summary.json")
    specs=$(python3 -c 'import json,sys
s = json.load(open(sys.argv[1]))
print(" ".join("%d:%d:%d" % ((t["n"],) + ((3, 1) if t["what"] == "record" else (1, 0) if t["what"] == "mask"
      else (2, 1) if t["what"].startswith("angle") else (1, 0))) for t in s["transforms"]))' "$tmp/a$d/summary.json")
    rbest=""
    for i in 1 2 3; do
        # reference wall, its CPU, and the executions' CPU alone (for the floor), of the best run
        r=$("$raw" $specs | sed 's/.*reference \([0-9.]*\) s wall (CPU [0-9.]* + \([0-9.]*\) = \([0-9.]*\) s)/\1 \3 \2/')
        if [ -z "$rbest" ] || [ "$(echo "$r $rbest" | awk '{print ($1 < $4)}')" = 1 ]; then rbest="$r"; fi
    done
    set -- $rbest
    rw=$1 rc=$2 ex=$3
    # the floor: the executions alone (CPU) over the cores, the result bytes written, the start
    bytes=$(cat "$tmp/a$d"/* | wc -c)
    # a new file each time, renamed over the last one as rebsim renames results.h5 over the old one;
    # through the page cache and with O_DIRECT (as rebsim writes results.h5's large datasets): the
    # faster of the two is the floor
    set -- $(best3 sh -c 'dd if=/dev/zero of="$1.new" bs=8M count="$2" 2>/dev/null && mv -f "$1.new" "$1"' sh "$tmp/floor" \
        $(( (bytes + 8388607) / 8388608 )))
    fc=$1
    set -- $(best3 sh -c 'dd if=/dev/zero of="$1.new" bs=8M count="$2" oflag=direct 2>/dev/null && mv -f "$1.new" "$1"' sh \
        "$tmp/floor" $(( (bytes + 8388607) / 8388608 )))
    fd=$1
    fw=$(awk -v a="$fc" -v b="$fd" 'BEGIN { print (b < a ? b : a) }')
    rm -f "$tmp/floor"
    set -- $(best3 "$cli" --version)
    sw=$1
    cores=$(nproc 2>/dev/null || echo 1)
    echo "== $d s at 25 kHz: $n samples; lengths planned: $specs"
    echo "rebsim analyze (whole process, results.h5 + summary.json): $aw s wall, $au + $as s CPU," \
         "peak RSS $((am / 1024)) MiB ($(awk -v m="$am" -v n="$n" 'BEGIN { printf "%.1f", m * 1024 / n }') bytes per sample)"
    echo "raw FFTW transforms of those lengths (plans + executions): $rw s wall, $rc s CPU"
    echo "floor: writing $((bytes / 1048576)) MiB into a fresh file $fw s (page cache $fc s, O_DIRECT $fd s)," \
         "process start $sw s," \
         "the executions alone $ex s CPU over $cores cores"
    if [ -x "$PY" ] && "$PY" -c 'import numpy, scipy, h5py' 2>/dev/null; then
        set -- $(best3 "$PY" "$here/analysis_numpy.py" "$g" "$tmp/pulse.wav" "$tmp/np$d.h5")
        echo "numpy/scipy chain (whole process, results in HDF5): $1 s wall, $2 + $3 s CPU, peak RSS $(($4 / 1024)) MiB"
        nw=$1
    else
        echo "numpy/scipy chain: skipped (/usr/bin/python3 without numpy, scipy, h5py)"
        nw=""
    fi
    awk -v a="$aw" -v r="$rw" -v p="$nw" -v fw="$fw" -v sw="$sw" -v ex="$ex" -v c="$cores" 'BEGIN {
        fl = fw + sw + ex / c
        printf "ratios: analyze / raw FFTW = %.2f (target <= 1.5)", a / r
        if (p != "") printf ", numpy / analyze = %.1f (target >= 10); numpy / floor (%.2f s) = %.1f, the most" \
            " any implementation writing these results could reach here", p / a, fl, p / fl
        printf "\n" }'
    rm -rf "$g" "$tmp/a$d" "$tmp/np$d.h5"
done
