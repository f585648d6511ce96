#!/bin/sh
# rebsim map: the generator's BPFO ridge where the ground truth puts it (envelope order map at 4.88
# in every frame, envelope rpm-frequency map at 4.88 x rpm / 60) with the speed from a generate
# folder, pre-generated markers, a tacho, a constant rpm and the vibration itself; the order tracks;
# formats and figures; CWRU 130's BPFO; bad input (one line, exit != 0, nothing written).
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_map
. "$(dirname "$0")/support/cli_scratch.sh"
# the figures load fontconfig, whose never-freed caches the program suppresses (cmd_paper.c): keep
# LeakSanitizer's statistics of that off stderr
LSAN_OPTIONS="${LSAN_OPTIONS:+$LSAN_OPTIONS:}print_suppressions=0"
export LSAN_OPTIONS
PY=/usr/bin/python3
have_py=0
[ -x "$PY" ] && "$PY" -c 'import h5py, numpy' 2>/dev/null && have_py=1
[ $have_py -eq 1 ] || oracle_missing "/usr/bin/python3 with h5py and numpy (the map contents)"
# ridge H5 ORDER [FREQ]: in H5's envelope order map the largest bin between 0.8 and 1.2 x ORDER lies
# within one bin of ORDER in every frame; with FREQ=1 also the envelope rpm-frequency map's rows
ridge() {
    [ $have_py -eq 1 ] || return 0
    "$PY" - "$@" <<'EOF'
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1]); q = float(sys.argv[2]); freq = len(sys.argv) > 3
g = f["envelope/order"]
nb, step, b0 = int(g.attrs["bins"]), g.attrs["bin_step"], g.attrs["bin0"]
m = g["map/amplitude"][:].reshape(-1, nb)
k = (b0 + step * np.arange(nb))
sel = (k > 0.8 * q) & (k < 1.2 * q)
peak = k[sel][np.argmax(m[:, sel], axis=1)]
bad = np.abs(peak - q) > step
print("envelope order map: %d frames, BPFO %.4g: peak off by more than one bin (%.3g) in %d" % (m.shape[0], q, step, bad.sum()))
ok = not bad.any()
if freq:
    g = f["envelope/frequency"]
    nb, step, b0 = int(g.attrs["bins"]), g.attrs["bin_step"], g.attrs["bin0"]
    r = g["rpm_map/amplitude"][:].reshape(-1, nb)
    rb = g["rpm_bins"]
    rpm = rb.attrs["axis_start"] + rb.attrs["axis_step"] * np.arange(r.shape[0])
    fb = b0 + step * np.arange(nb)
    off = 0; rows = 0
    for i in range(r.shape[0]):
        if rb["frames"][i] == 0: continue
        fq = q * rpm[i] / 60; s = (fb > 0.8 * fq) & (fb < 1.2 * fq)
        rows += 1
        # the rpm bin spans +/- half a step: the line moves by q x step / 120 Hz within it
        if abs(fb[s][np.argmax(r[i, s])] - fq) > step + q * rb.attrs["axis_step"] / 120: off += 1
    print("envelope rpm-frequency map: %d rpm bins with frames, peak off in %d" % (rows, off))
    ok = ok and off == 0 and rows > 0
sys.exit(0 if ok else 1)
EOF
}
run_ok() {
    label=$1; shift
    "$cli" "$@" >"$tmp/o" 2>"$tmp/e" || { bad "$label: exit $? ($(cat "$tmp/e"))"; return 1; }
    [ -s "$tmp/e" ] && bad "$label: printed to stderr: $(cat "$tmp/e")"
    return 0
}

# 1. a generated run-up (2 s, 600 -> 1800 rpm): the folder's speed.wav
"$cli" generate -o "$tmp/ramp" --duration 2 --speed ramp --start-rpm 600 --end-rpm 1800 --quiet || bad "generate"
run_ok "folder" map "$tmp/ramp" -o "$tmp/m1" --plot && ridge "$tmp/m1/maps.h5" 4.88 freq || bad "folder: BPFO ridge"
for f in plot_spectrogram plot_rpm_frequency plot_rpm_order plot_order_tracks; do
    for e in png svg; do [ -s "$tmp/m1/$f.$e" ] || bad "--plot: $f.$e missing"; done
done
if [ $have_py -eq 1 ]; then
    "$PY" "$(dirname "$0")/support/png_check.py" "$tmp/m1/plot_spectrogram:1100" "$tmp/m1/plot_rpm_order:1100" \
        "$tmp/m1/plot_order_tracks:1000" || bad "figures not valid"
    "$PY" - "$tmp/m1/maps.h5" <<'EOF' || bad "maps.h5 layout or order tracks"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1])
for g in ("signal/frequency", "signal/order", "envelope/frequency", "envelope/order"):
    a = f[g].attrs
    assert f[g]["map/amplitude"].size == a["frames_count"] * a["bins"], g
    assert f[g]["frames/rpm"].size == a["frames_count"], g
t = f["order_tracks/envelope"]
cols = list(t.attrs["columns"])
assert cols == ["rpm", "order_1", "order_2", "order_4_88", "order_9_76", "order_14_64"], cols
bp, o1 = t["order_4_88"][:], t["order_1"][:]
# the fault order dominates the envelope; no shaft line in the hybrid model
assert np.all(bp > 5 * o1), (bp, o1)
rpm = t["rpm"][:]
assert rpm.min() > 550 and rpm.max() < 1850 and np.all(np.diff(rpm) > 0), rpm
EOF
fi

# 2. the other speed sources
run_ok "--markers" map "$tmp/ramp/signal.wav" --markers "$tmp/ramp/marker.wav" --marker-order 4.88 \
    --maps envelope-order -o "$tmp/m2" && ridge "$tmp/m2/maps.h5" 4.88 || bad "--markers: BPFO ridge"
run_ok "--speed-from-vibration" map "$tmp/ramp" --speed-from-vibration --rpm-range 500,2000 \
    --maps envelope-order,envelope-frequency -o "$tmp/m3" && ridge "$tmp/m3/maps.h5" 4.88 freq || bad "tacholess: BPFO ridge"
grep -q "tacholess" "$tmp/o" || bad "--speed-from-vibration: not reported"
"$cli" generate -o "$tmp/ref" --quiet --fm-amp 0 || bad "generate constant"
# a tacho: one 20 % pulse per revolution at 1000 rpm, one CSV column at 25 kHz
awk 'BEGIN { print "tacho"; for (i = 0; i < 25000; i++) { a = i / 25000 * 1000 / 60; f = a - int(a); print (f < 0.2 ? 5 : 0) } }' \
    >"$tmp/tacho.csv"
run_ok "--tacho" map "$tmp/ref/signal.wav" --tacho "$tmp/tacho.csv" --order 4.88 --maps envelope-order --frame-rev 4 \
    -o "$tmp/m4" && ridge "$tmp/m4/maps.h5" 4.88 || bad "--tacho: BPFO ridge"
run_ok "--rpm" map "$tmp/ref/signal.wav" --rpm 1000 --order 4.88 --maps envelope-order,frequency --frame-rev 4 \
    --format csv -o "$tmp/m5" && [ -s "$tmp/m5/map_order.csv" ] && [ -s "$tmp/m5/map_frequency.csv" ] \
    && [ -s "$tmp/m5/envelope_order_tracks.csv" ] || bad "--rpm --format csv: $(ls "$tmp/m5" | tr '\n' ' ')"

# 3. CWRU 130 (outer race, X130RPM 1796): BPFO 3.5848 in the envelope order map
mat="${REB_DATA_DIR:-}/cwru/130.mat"
if [ -f "$mat" ]; then
    run_ok "CWRU 130" map "$mat" --fs 12000 --variable X130_DE_time --bearing 6205 --fault outer \
        --maps envelope-order --frame-rev 32 -o "$tmp/cw" && ridge "$tmp/cw/maps.h5" 3.5848 || bad "CWRU 130: BPFO ridge"
    grep -q "X130RPM" "$tmp/o" || bad "CWRU 130: rpm not taken from X130RPM"
else
    echo "skipped: CWRU 130 (${REB_DATA_DIR:-../shared/data}/cwru absent)"
fi

# 4. bad input: one line, exit != 0, nothing written
fails_cleanly "two sources" map "$tmp/ramp" --rpm 1000 --speed "$tmp/ramp/speed.wav"
fails_cleanly "no speed" map "$tmp/ramp/signal.wav" --order 4.88
fails_cleanly "unknown map" map "$tmp/ramp" --maps waterfall
fails_cleanly "overlap" map "$tmp/ramp" --overlap 1
fails_cleanly "frame too long" map "$tmp/ramp" --frame 5
fails_cleanly "frame-rev too long" map "$tmp/ramp" --frame-rev 100
fails_cleanly "tacholess without range" map "$tmp/ramp" --speed-from-vibration
printf 'v\n10\nnan\n' >"$tmp/nan.csv"
fails_cleanly "NaN speed" map "$tmp/ramp" --speed "$tmp/nan.csv"
# the folder's speed.wav is read ahead with the signal (a second thread): cut short, it is still
# refused in its turn, naming it
cp -r "$tmp/ramp" "$tmp/ramp_cut"
head -c 30000 "$tmp/ramp/speed.wav" >"$tmp/ramp_cut/speed.wav"
fails_cleanly "folder speed cut" map "$tmp/ramp_cut"
grep -qF "rebsim map: error: speed: $tmp/ramp_cut/speed.wav: truncated" "$tmp/e" || bad "folder speed cut: $(cat "$tmp/e")"
exit $fail
