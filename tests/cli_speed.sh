#!/bin/sh
# rebsim speed: the tacholess speed of generated signals (the sine-FM reference case and a
# 600 -> 1800 rpm run-up) within 1 % RMS of the true speed, with the built-in SYNTHETIC pulse and a
# measured pulse cut by `rebsim pulse select` from the impact-pyfrf hits; CWRU 130 within 1 % of its
# recorded rpm; every result format; the figure; bad input (one line, exit != 0, nothing written).
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_speed
. "$(dirname "$0")/support/cli_scratch.sh"
# the figures load fontconfig, whose never-freed caches the program suppresses (cmd_paper.c): keep
# LeakSanitizer's statistics of that off stderr
LSAN_OPTIONS="${LSAN_OPTIONS:+$LSAN_OPTIONS:}print_suppressions=0"
export LSAN_OPTIONS
PY=/usr/bin/python3
have_py=0
[ -x "$PY" ] && "$PY" -c 'import h5py, numpy' 2>/dev/null && have_py=1
[ $have_py -eq 1 ] || oracle_missing "/usr/bin/python3 with h5py and numpy"
# pycheck FILE EXPR: a Python expression on the parsed JSON `s`
pycheck() {
    [ $have_py -eq 1 ] || return 0
    "$PY" -c 'import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if eval(sys.argv[2]) else 1)' "$1" "$2"
}
# speed_ok LABEL DIR RANGE [options]: rebsim speed on a generate folder, RMS error below 1 %
speed_ok() {
    label=$1; dir=$2; range=$3; shift 3
    "$cli" speed "$dir" --rpm-range "$range" -o "$dir.sp" "$@" >"$tmp/o" 2>"$tmp/e" || { bad "$label: exit $? ($(cat "$tmp/e"))"; return; }
    grep -q "against the true speed" "$tmp/o" || bad "$label: no error report: $(cat "$tmp/o")"
    pycheck "$dir.sp/summary.json" 's["rms_error_pct"] < 1.0 and s["span_rms_error_pct"] < 1.0' \
        || bad "$label: not within 1 % RMS: $(grep error_pct "$dir.sp/summary.json" | tr -d '\n ')"
    echo "$label: $(grep -E '"(rms|max|span_rms)_error_pct"' "$dir.sp/summary.json" | tr -d '\n ')"
}

# 1. the reference case and a run-up, built-in SYNTHETIC pulse
"$cli" generate -o "$tmp/ref" --quiet || bad "generate ref"
"$cli" generate -o "$tmp/ramp" --speed ramp --start-rpm 600 --end-rpm 1800 --quiet || bad "generate ramp"
speed_ok "reference case (SYNTHETIC pulse)" "$tmp/ref" 500,1500 --plot
speed_ok "ramp 600-1800 rpm (SYNTHETIC pulse)" "$tmp/ramp" 500,2000
S="$tmp/ref.sp/summary.json"
pycheck "$S" 's["shaft_markers"] == 16 and abs(s["order_markers"] - 80) <= 2 and s["order"] == 4.88' \
    || bad "reference case: marker counts or order ($(grep markers "$S" | tr -d '\n '))"
for e in png svg; do [ -s "$tmp/ref.sp/plot_speed.$e" ] || bad "--plot: plot_speed.$e missing"; done
[ -s "$tmp/ref.sp/speed.h5" ] || bad "speed.h5 missing"
if [ $have_py -eq 1 ]; then
    "$PY" - "$tmp/ref.sp/speed.h5" "$tmp/ref/speed.wav" <<'EOF' || bad "speed.h5 content"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1])
sp = f["speed"]
est, rpm, true = sp["speed_hz"][:], sp["speed_rpm"][:], sp["true_hz"][:]
assert est.size == 25000 and sp.attrs["axis_name"] == "t_s" and sp["speed_hz"].attrs["unit"] == "Hz", "layout"
assert np.allclose(rpm, 60 * est, rtol=1e-15), "rpm column"
err = np.sqrt(np.mean((est - true) ** 2)) / true.mean()
assert abs(100 * err - f.attrs["rms_error_pct"]) < 1e-9, (err, f.attrs["rms_error_pct"])
m = f["markers_shaft"]["t_s"][:]
assert m.size == 16 and np.all(np.diff(m) > 0), "markers"
# one revolution between markers: the integral of the estimated speed between them is 1
t = np.arange(est.size) / 25000.0
cum = np.concatenate([[0], np.cumsum(0.5 * (est[1:] + est[:-1]) / 25000.0)])
rev = np.interp(m, t, cum)
assert np.all(np.abs(np.diff(rev) - 1) < 1e-6), np.diff(rev)
EOF
fi

# 2. the other formats
for fmt in csv mat npy; do
    "$cli" speed "$tmp/ref" --rpm-range 500,1500 --format $fmt -o "$tmp/f_$fmt" --quiet 2>"$tmp/e" || bad "--format $fmt: $(cat "$tmp/e")"
done
[ -s "$tmp/f_csv/speed.csv" ] && head -1 "$tmp/f_csv/speed.csv" | grep -q '^t_s,speed_hz,speed_rpm,true_hz$' || bad "--format csv: speed.csv"
[ -s "$tmp/f_csv/ridge.csv" ] && [ -s "$tmp/f_csv/markers_shaft.csv" ] || bad "--format csv: ridge/markers"
[ -s "$tmp/f_mat/speed.mat" ] || bad "--format mat"
[ -s "$tmp/f_npy/speed_speed_hz.npy" ] && [ -s "$tmp/f_npy/speed_index.json" ] || bad "--format npy: $(ls "$tmp/f_npy" | tr '\n' ' ')"

# 3. a measured pulse, cut from the impact-pyfrf hits by rebsim pulse select
data="${REB_DATA_DIR:-}/impact-pyfrf"
if [ -f "$data/impact1_resp.f32" ]; then
    for k in 1 2 3 4 5; do cat "$data/impact${k}_resp.f32"; done >"$tmp/rec.f32"
    "$cli" pulse select "$tmp/rec.f32" --fs 25600 --full-scale 520 -o "$tmp/pulse.wav" >"$tmp/o" 2>"$tmp/e" \
        || bad "pulse select: $(cat "$tmp/e")"
    "$cli" generate --pulse "$tmp/pulse.wav" -o "$tmp/mref" --quiet || bad "generate --pulse"
    "$cli" generate --pulse "$tmp/pulse.wav" --speed ramp --start-rpm 600 --end-rpm 1800 -o "$tmp/mramp" --quiet \
        || bad "generate --pulse ramp"
    speed_ok "reference case (measured pulse)" "$tmp/mref" 500,1500
    speed_ok "ramp 600-1800 rpm (measured pulse)" "$tmp/mramp" 500,2000
else
    echo "skipped: measured pulse ($data absent)"
fi

# 4. CWRU 130: outer race, 12 kHz, X130RPM = 1796; BPFO impacts in the envelope
mat="${REB_DATA_DIR:-}/cwru/130.mat"
if [ -f "$mat" ]; then
    "$cli" speed "$mat" --fs 12000 --variable X130_DE_time --bearing 6205 --fault outer --rpm-range 1000,2500 \
        -o "$tmp/cw" >"$tmp/o" 2>"$tmp/e" || bad "CWRU 130: exit ($(cat "$tmp/e"))"
    pycheck "$tmp/cw/summary.json" 's["true_speed"] == "X130RPM" and s["max_error_pct"] < 1.0 and abs(s["mean_rpm"] / 1796 - 1) < 0.01' \
        || bad "CWRU 130: not within 1 % of X130RPM: $(cat "$tmp/o")"
    echo "CWRU 130: $(head -2 "$tmp/o" | tail -1)"
else
    echo "skipped: CWRU 130 (${REB_DATA_DIR:-../shared/data}/cwru absent)"
fi

# 5. bad input: one line, exit != 0, nothing written
fails_cleanly "no range" speed "$tmp/ref"
grep -q -- "--rpm-range" "$tmp/e" || bad "no range: message does not name --rpm-range"
fails_cleanly "bad range" speed "$tmp/ref" --rpm-range 1500,500
grep -q -- "--rpm-range" "$tmp/e" || bad "bad range: message does not name --rpm-range"
fails_cleanly "no order" speed "$tmp/ref/signal.wav" --rpm-range 500,1500
grep -q -- "--order" "$tmp/e" || bad "no order: message does not name --order"
fails_cleanly "bandwidth" speed "$tmp/ref" --rpm-range 500,1500 --bandwidth 50
grep -q -- "--bandwidth" "$tmp/e" || bad "bandwidth: message does not name --bandwidth"
fails_cleanly "band above" speed "$tmp/ref" --rpm-range 500,9000
grep -q -- "--rpm-range" "$tmp/e" || bad "band above: message does not name the option"
fails_cleanly "harmonics" speed "$tmp/ref" --rpm-range 500,1500 --track-harmonics 0
grep -q -- "--track-harmonics" "$tmp/e" || bad "harmonics: message does not name --track-harmonics"
printf 'v\n1\n2\nnan\n3\n' >"$tmp/nan.csv"
fails_cleanly "NaN sample" speed "$tmp/nan.csv" --fs 1000 --order 1 --rpm-range 100,200
fails_cleanly "missing file" speed "$tmp/nothing.wav" --order 1 --rpm-range 100,200
fails_cleanly "short true speed" speed "$tmp/ref" --rpm-range 500,1500 --true-speed "$tmp/nan.csv"
# the folder's speed.wav (the truth) is read ahead with the signal (a second thread): cut short, it
# is still refused in its turn, naming it
cp -r "$tmp/ref" "$tmp/ref_cut"
head -c 30000 "$tmp/ref/speed.wav" >"$tmp/ref_cut/speed.wav"
fails_cleanly "folder truth cut" speed "$tmp/ref_cut" --rpm-range 500,1500
grep -qF "rebsim speed: error: true speed: $tmp/ref_cut/speed.wav: truncated" "$tmp/e" || bad "folder truth cut: $(cat "$tmp/e")"
exit $fail
