#!/bin/sh
# Seed corpora and dictionaries of the fuzz targets, made at build time (not kept in git): the
# project's own writers (rebsim generate in every format, its meta.json, impacts.csv), the spec
# examples of docs/dataset.md and tests/cli_dataset.sh, hand-written speed files and .npy headers,
# and, when Debian's python3-numpy / python3-scipy are there, .npy and .mat files from them.
# The JSON dictionaries list the keys the parsers know, taken from their sources.
# usage: sh fuzz/make-seeds.sh path/to/rebsim OUT
# SPDX-License-Identifier: GPL-3.0-or-later
set -eu
REB=$1
OUT=$2
SRC=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$OUT"
for t in audio raw text speed mat npy spec meta dict; do mkdir -p "$OUT/$t"; done
W=$(mktemp -d "${TMPDIR:-/tmp}/rebsim-seeds.XXXXXX")
trap 'rm -rf "$W"' EXIT

# --- generate: small signals in every format, and their meta.json (every speed family, bearings)
i=0
for args in "" "--speed constant" "--speed ramp --start-rpm 600 --end-rpm 1800" "--speed random --bandwidth 3" \
            "--bearing 6205 --fault inner --load-zone 0.5" "--elements 9 --element-diameter 7.94 --pitch-diameter 39 --fault ball" \
            "--mode overlap --amplitude power --amp-power 2 --snr 10" "--cage-mod 0.3 --amp-scatter 0.1 --jitter 0" \
            "--fs 8000 --start-phase 0.5 --seed 7" "--format csv" "--format f32" "--format mat"; do
  i=$((i + 1))
  # shellcheck disable=SC2086
  "$REB" generate --duration 0.02 $args -o "$W/g$i" --quiet
  cp "$W/g$i/meta.json" "$OUT/meta/meta-$i.json"
done
cp "$W/g1/signal.wav" "$OUT/audio/signal.wav"
cp "$W/g1/marker.wav" "$OUT/audio/marker.wav"
cp "$W/g11/signal.f32" "$OUT/raw/signal.f32"
head -c 800 "$W/g11/speed.f32" > "$OUT/raw/speed.f32"
cp "$W/g12/signal.mat" "$OUT/mat/signal.mat"
cp "$W/g12/speed.mat" "$OUT/mat/speed.mat"
head -c 2000 "$W/g10/signal.csv" > "$OUT/text/signal.csv"
cp "$W/g1/impacts.csv" "$OUT/text/impacts.csv"
# a time column, a semicolon table with decimal commas, whitespace columns with a comment
awk 'BEGIN { print "time [s],accel,force"; for (k = 0; k < 40; k++) printf "%.9f,%.6f,%.3f\n", k / 48000, sin(k), k }' > "$OUT/text/time-column.csv"
awk 'BEGIN { print "t;v"; for (k = 0; k < 20; k++) printf "%d,%03d;%d,5\n", k / 10, k % 10 * 100, k }' > "$OUT/text/semicolon.csv"
printf '# x y\n1 2\n3 4\n  5\t6  \n' > "$OUT/text/blanks.txt"

# --- speed files: header units, --speed-unit, any rate
printf 't,rpm\n0,600\n0.01,900\n0.02,1200\n' > "$OUT/speed/rpm.csv"
printf 'time_s;speed [Hz]\n0;10\n0,005;12,5\n0,02;20\n' > "$OUT/speed/hz-semicolon.csv"
printf '0 10\n0.5 0\n1 15\n' > "$OUT/speed/no-header.txt"
awk 'BEGIN { print "t_s,temperature,shaft rev/min"; for (k = 0; k < 30; k++) printf "%.4f,20,%.1f\n", k * 0.001, 1000 + 300 * sin(k / 5) }' > "$OUT/speed/three-columns.csv"

# --- npy: hand-made headers (1-D f8, 2-D time row + values, big-endian i2, Fortran order)
npy() { # file dict data-printf-format
  dict=$1
  len=$(( ${#dict} + 1 ))
  total=$(( 10 + len ))
  pad=$(( (64 - total % 64) % 64 ))
  hl=$(( len + pad ))
  { printf '\223NUMPY\001\000'; printf "\\$(printf %03o $((hl % 256)))\\$(printf %03o $((hl / 256)))"
    printf '%s' "$dict"; printf "%${pad}s" ''; printf '\n'; printf "$3"; } > "$OUT/npy/$2"
}
npy "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }" f8.npy '\000\000\000\000\000\000\360\077\000\000\000\000\000\000\000\100\000\000\000\000\000\000\010\100\000\000\000\000\000\000\020\100'
npy "{'descr': '>i2', 'fortran_order': True, 'shape': (2, 3), }" i2-be-fortran.npy '\000\001\000\004\377\376\000\005\001\054\200\000'
npy "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }" f4-2x2.npy '\000\000\000\000\000\000\200\076\000\000\200\077\000\000\000\100'
if /usr/bin/python3 -c 'import numpy' 2>/dev/null; then
  /usr/bin/python3 - "$OUT/npy" <<'EOF'
import sys, numpy as np
d = sys.argv[1]
t = np.arange(64) / 25600.0
np.save(d + '/time-force-resp.npy', np.vstack([t, np.sin(2 * np.pi * 1000 * t), np.cos(t)]))
np.save(d + '/u1.npy', np.arange(32, dtype=np.uint8))
np.save(d + '/i8-columns.npy', np.arange(24, dtype='<i8').reshape(8, 3))
EOF
fi

# --- mat: besides the project's own files, scipy's v4/v5/compressed ones with cells and structs
if /usr/bin/python3 -c 'import scipy.io' 2>/dev/null; then
  /usr/bin/python3 - "$OUT/mat" <<'EOF'
import sys, numpy as np, scipy.io as sio
d = sys.argv[1]
v = {'x': np.sin(np.arange(50) / 3.0), 'fs': 1000.0, 'c': np.array([np.arange(3.0), 'ab'], dtype=object),
     's': {'a': np.arange(4, dtype=np.int16), 'b': 'txt'}, 'z': np.array([1 + 2j])}
sio.savemat(d + '/scipy-v5.mat', v)
sio.savemat(d + '/scipy-v5-compressed.mat', v, do_compression=True)
sio.savemat(d + '/scipy-v4.mat', {'x': np.arange(20.0), 'fs': 500.0}, format='4')
EOF
fi

# --- dataset specs: every JSON block of docs/dataset.md, the spec of tests/cli_dataset.sh, and
#     short ones whose example 0 the target generates
awk '/^```json/ { on = 1; n++; f = sprintf("%s/spec/docs-%d.json", out, n); next } /^```/ { on = 0 } on { print > f }' \
  out="$OUT" "$SRC/docs/dataset.md"
awk '/^cat > "\$T\/spec.json" <</ { on = 1; next } /^EOF/ { on = 0 } on' "$SRC/tests/cli_dataset.sh" > "$OUT/spec/cli-dataset.json"
printf '{"seed": 3, "params": {"duration_s": 0.02, "fs_hz": 12000}, "classes": [{"fault": "outer", "order": 3.58, "examples": 2}, {"fault": "healthy", "examples": 1, "params": {"snr_db": 5}}]}\n' > "$OUT/spec/short.json"
printf '{"seed": 9, "bearing": "6205", "params": {"duration_s": 0.01, "speed": {"choice": ["sine", "ramp", "random"]}, "jitter": {"uniform": [0, 0.05]}, "severity": {"normal": {"mean": 1, "std": 0.2, "min": 0.5, "max": 1.5}}}, "classes": [{"fault": "inner", "examples": 3, "params": {"load_zone_depth": [0, 0.5]}}, {"fault": "ball", "examples": 1}]}\n' > "$OUT/spec/distributions.json"
printf '{"seed": 1, "run_to_failure": {"duration_s": 0.05, "law": "step", "steps": [[0.01, 0.5], [0.03, 1]], "onset_s": 0.005, "severity_start": 0.1, "severity_end": 1, "window_s": 0.01, "block_s": 0.01, "fault": "outer", "order": 3.58, "params": {"fs_hz": 8000}}}\n' > "$OUT/spec/rtf-step.json"

# --- dictionaries: the keys the JSON parsers know, from their sources, plus JSON tokens
{
  for tok in '{' '}' '[' ']' ':' ',' 'null' 'true' 'false' '0' '-1' '1e308' '-0.0' '4.88' '"'; do printf '"%s"\n' "$(printf '%s' "$tok" | sed 's/"/\\"/g')"; done
} > "$W/json.tok"
{ cat "$W/json.tok"; grep -o '"[a-z_0-9]*"' "$SRC/src/dataset/spec.c" | sort -u | sed 's/"\(.*\)"/"\\"\1\\""/'; } > "$OUT/dict/spec.dict"
{ cat "$W/json.tok"; grep -o '[FE]("[a-z_0-9]*"' "$SRC/src/model/genjob.c" | sed 's/^[FE](//' | sort -u | sed 's/"\(.*\)"/"\\"\1\\""/'
  printf '"\\"parameters\\""\n"\\"inputs\\""\n'
  grep -o '"[a-z0-9]*"' "$SRC/src/model/genjob.c" | sort -u | sed 's/"\(.*\)"/"\\"\1\\""/'; } > "$OUT/dict/meta.dict"
n=$(find "$OUT" -type f | wc -l)
echo "fuzz seeds: $n files in $OUT"
