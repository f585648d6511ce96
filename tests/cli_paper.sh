#!/bin/sh
# rebsim paper: the reference run writes every figure as a valid, non-blank PNG of the stated size
# and a valid SVG, and report.md/report.html carry the paper's numbers; a failing run leaves
# nothing; a measured hit recording (shared data, when present) replaces the built-in pulse.
# Python (standard library only) checks the files: one interpreter per run folder, since starting
# Python dozens of times costs more than the run itself on a loaded machine.
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_paper
. "$(dirname "$0")/support/figure_test.sh"

FIGS="fig03_hits fig04_decay fig05_trimmed fig06_trimmed_spectra fig07_pulse fig08_pulse_zoom fig09_speed
fig10_impact_rate fig11_variable_period fig12_frf fig13_signal fig14_spectrum_mask fig15_envelope
fig16_phase_marker fig17_marker_recovery fig18_shaft_marker fig19_marker_speed fig20_angle_domain
fig21_order_spectra"

# check.py DIR FIG[:HEIGHT[:pixels]] ... -- [ASSERTION ...]
# PNG and SVG checks of tests/support/png_check.py (1200 wide, height as given, valid zlib data,
# more than 20 kB; with "pixels" decoded and not blank; SVG with viewBox 0 0 1200 H and >= 50
# paths); both linked from report.md and report.html.
# ASSERTION: a Python expression over the key=value pairs of report.md's machine-readable line.
cat >"$tmp/check.py" <<'PYEOF'
import os, re, sys
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.environ['PNG_CHECK_DIR'])
from png_check import png, svg  # tests/support/png_check.py, shared with cli_plot.sh

d = sys.argv[1]
args = sys.argv[2:]
figs, asserts = (args[:args.index('--')], args[args.index('--') + 1:]) if '--' in args else (args, [])
md = open(os.path.join(d, 'report.md'), encoding='utf-8').read()
html = open(os.path.join(d, 'report.html'), encoding='utf-8').read()
bad = 0
def fail(msg):
    global bad
    print('FAIL: ' + msg)
    bad = 1
for spec in figs:
    parts = spec.split(':')
    name = parts[0]
    want = int(parts[1]) if len(parts) > 1 and parts[1] else None
    for ext, check in (('png', lambda p: png(p, want, 'pixels' in parts)), ('svg', svg)):
        p = os.path.join(d, name + '.' + ext)
        e = check(p) if os.path.exists(p) else 'missing'
        if e: fail('%s/%s.%s: %s' % (d, name, ext, e))
    if 'src="%s.png"' % name not in html: fail('report.html does not show %s.png' % name)
    if '(%s.png)' % name not in md: fail('report.md does not show %s.png' % name)
m = re.search(r'^Machine-readable: `(.*)`$', md, re.M)
if asserts and not m:
    fail('report.md has no machine-readable line')
elif asserts:
    kv = dict(t.split('=') for t in m.group(1).split())
    v = {k: (tuple(float(x) for x in s.split(',')) if ',' in s else float(s)) for k, s in kv.items()}
    for a in asserts:
        if not eval(a, {}, v): fail('%s  [%s]' % (a, m.group(1)))
sys.exit(bad)
PYEOF

# 1. the reference run with the built-in pulse
out="$tmp/paper"
"$cli" paper -o "$out" >"$tmp/o" 2>"$tmp/e" || { echo "FAIL: paper exit: $(cat "$tmp/e")"; exit 1; }
[ -s "$tmp/e" ] && bad "paper printed to stderr: $(cat "$tmp/e")"
# exactly the figures and the two reports: no scratch or temporary files left behind
count=$(ls -A "$out" | wc -l)
[ "$count" -eq 42 ] || bad "expected 42 files (19 figures x 2, 2 reports, summary.json, base_pulse.mat), found $count: $(ls -A "$out" | tr '\n' ' ')"
grep -q "SYNTHETIC" "$out/report.md" || bad "report.md does not say the pulse is SYNTHETIC"
grep -q "SYNTHETIC" "$out/report.html" || bad "report.html does not say the pulse is SYNTHETIC"
grep -q "SYNTHETIC" "$tmp/o" || bad "stdout does not say the pulse is SYNTHETIC"
# Figure sizes: 1200 wide, a 4-panel figure 1100 high, single panels 600.
# Numbers: impacts 4.88 x 16.67 Hz x 1 s = 81.3 intervals, first impact at t = 0 -> 82 (paper 82);
# mean period 1 / (4.88 x 16.667) = 0.012295 s, 2 % jitter on 81 intervals moves it by ~3e-5
# (1 sigma); mask resolution fs / round(T fs) = 25000 / 307 = 81.4 Hz (paper 82 Hz); +/- 5.5 Hz
# around 16.667 Hz gives (max - min) / mean = 66 % (the paper quotes 60 %); markers 16 and 80 +/- 1;
# each marker set's order line within one order bin (1 / 16.67 rev = 0.06) of BPFO; the paper's
# conclusion: order tracking sharpens the line smeared in the Hz spectrum, and the reconstructed
# markers' lines are "clearly smeared" (Sec. 3.2.5) where it shows, at 3x-5x: their mean sharpness
# there lies 0.15 or more below the pre-generated markers' (0.70 / 0.68 against 0.94 for seed 1;
# 0.2-0.6 below over seeds 1-5, tests/test_order.c), whose every harmonic keeps the 0.95 the FRF
# amplitude law's sidebands leave; every line above its noise floor; the built-in SYNTHETIC pulse's
# amplitude law varies over the speed range (0.59 .. 1.49: its 20 Hz mount mode, issue 10 item 6);
# in the simulated recording hit 2 saturates and hit 4 covers most of the range.
python3 "$tmp/check.py" "$out" $FIGS fig05_trimmed:1100 fig09_speed:600:pixels fig21_order_spectra:1100:pixels -- \
    'abs(impacts - 82) <= 1' \
    'abs(mean_period_s - 0.012295) < 1.2e-4' \
    'abs(mask_resolution_hz - 25000 / round(mean_period_s * 25000)) < 1e-3 and 80 < mask_resolution_hz < 83' \
    'abs(fluctuation_pct - 66.0) < 0.05' \
    'shaft_markers == 16 and abs(bearing_markers - 80) <= 1 and pregen_markers == impacts' \
    'all(abs(p - 4.88) <= 0.061 for p in peak_order)' \
    'min(sharpness) > hz_sharpness + 0.2' \
    'all(x > 0.92 for x in sharpness_h_pregenerated) and len(sharpness_h_shaft) == len(sharpness_h_bearing) == 5' \
    'max(sum(sharpness_h_shaft[2:]), sum(sharpness_h_bearing[2:])) / 3 < sum(sharpness_h_pregenerated[2:]) / 3 - 0.15' \
    'all(above_floor_pregenerated) and all(above_floor_shaft) and all(above_floor_bearing)' \
    'amp_min < 0.65 and amp_max > 1.4' \
    'hits == 4 and chosen_hit == 4' || fail=1
# the report's analysis numbers are the pipeline's (summary.json of the same run, rebsim analyze's keys)
python3 - "$out" <<'PYEOF' || bad "report.md and summary.json disagree"
import json, os, re, sys
d = sys.argv[1]
md = open(os.path.join(d, "report.md")).read()
v = dict(t.split("=") for t in re.search(r"^Machine-readable: `(.*)`$", md, re.M).group(1).split())
s = json.load(open(os.path.join(d, "summary.json")))
m = s["marker_sets"]
sets = ("pregenerated", "shaft", "bearing")
ok = (abs(float(v["mask_resolution_hz"]) - s["mask"]["resolution_hz"]) < 5e-4
      and int(v["pregen_markers"]) == m["pregenerated"]["markers"] and int(v["shaft_markers"]) == m["shaft"]["markers"]
      and int(v["bearing_markers"]) == m["bearing"]["markers"]
      and all(abs(float(p) - m[k]["fault_orders"][0]["peak_order"]) < 5e-5 for p, k in zip(v["peak_order"].split(","), sets))
      and all(abs(float(p) - m[k]["fault_orders"][0]["sharpness"]) < 5e-5 for p, k in zip(v["sharpness"].split(","), sets))
      and abs(float(v["hz_sharpness"]) - s["envelope"]["fault_lines"][0]["sharpness"]) < 5e-5
      and all(len(m[k]["fault_orders"]) == 5 for k in sets)
      and all(abs(float(x) - m[k]["fault_orders"][h]["sharpness"]) < 5e-5
              for k in sets for h, x in enumerate(v["sharpness_h_" + k].split(",")))
      and all(int(x) == int(m[k]["fault_orders"][h]["above_floor"])
              for k in sets for h, x in enumerate(v["above_floor_" + k].split(","))))
sys.exit(0 if ok else 1)
PYEOF

# Fig. 14's zoom (its caption: "zooms on ... at F Hz: LO to HI Hz") holds every frequency given
zoom_has() { # DIR HZ...
    d="$1"; shift
    python3 - "$d/report.md" "$@" <<'PYEOF'
import re, sys
m = re.search(r"zooms on the pulse's dominant resonance, the mask's largest bin at ([0-9.]+) Hz: ([0-9.]+) to ([0-9.]+) Hz",
              open(sys.argv[1]).read())
sys.exit(0 if m and all(float(m.group(2)) <= float(f) <= float(m.group(3)) for f in sys.argv[2:]) else 1)
PYEOF
}
# the built-in pulse's dominant mode, 1.85 kHz, is the zoom's (summary.json: the mask's peak)
zoom_has "$out" 1850 && ! zoom_has "$out" 6300 || bad "Fig. 14 zoom is not on the built-in pulse's 1.85 kHz mode"
python3 -c 'import json,sys; m=json.load(open(sys.argv[1]))["mask"]; sys.exit(0 if 1700 < m["peak_hz"] < 2000 and m["peak_band_hz"][0] <= m["peak_hz"] <= m["peak_band_hz"][1] else 1)' \
    "$out/summary.json" || bad "summary.json mask peak"

# 2. determinism: the same seed gives the same report and figures
"$cli" paper -o "$tmp/again" >/dev/null 2>&1 || bad "second run failed"
cmp -s "$out/report.md" "$tmp/again/report.md" || bad "report.md differs between two runs"
cmp -s "$out/fig13_signal.png" "$tmp/again/fig13_signal.png" || bad "fig13 differs between two runs"
rm -rf "$tmp/again"

# 3. failures: one error line, exit != 0, nothing written
"$cli" paper >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] || bad "no -o: exit code"
"$cli" paper -o "$tmp/x" --pulse a.wav --recording b.wav >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] || bad "--pulse with --recording: exit code"
"$cli" paper -o "$tmp/x" --seed -3 >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] || bad "--seed -3: exit code"
"$cli" paper -o "$tmp/x" --pulse "$tmp/nonexistent.wav" >/dev/null 2>"$tmp/e"
[ $? -eq 1 ] || bad "missing pulse file: exit code"
[ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "missing pulse file: not one line: $(cat "$tmp/e")"
[ -e "$tmp/x" ] && bad "a failed run left $tmp/x behind"
"$cli" paper -o "$tmp/no/such/dir" >/dev/null 2>"$tmp/e" && bad "missing parent folder accepted"

"$cli" paper -o "$tmp/x" --channel 1 >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] && grep -q -- "--channel applies to --pulse or --recording" "$tmp/e" || bad "--channel without a file: $(cat "$tmp/e")"

# 4. a measured hammer hit (shared data): the chosen hit becomes the pulse, said in the report
data="${REB_DATA_DIR:-../shared/data}/impact-pyfrf"
rec="$data/impact1_resp.f32"
if [ -f "$rec" ]; then
    "$cli" paper -o "$tmp/meas" --recording "$rec" --fs-in 25600 >/dev/null 2>"$tmp/e" \
        || bad "measured recording: $(cat "$tmp/e")"
    [ -s "$tmp/e" ] && bad "a clean measured hit printed to stderr: $(cat "$tmp/e")"
    if [ -s "$tmp/meas/report.md" ]; then
        grep -q "measured: hit 1 of 1" "$tmp/meas/report.md" || bad "measured provenance missing"
        grep -q "SYNTHETIC" "$tmp/meas/report.md" && bad "measured run calls its pulse SYNTHETIC"
        grep -q "WARNING" "$tmp/meas/report.md" && bad "a clean measured hit is warned about"
        python3 "$tmp/check.py" "$tmp/meas" fig03_hits:950 fig07_pulse:600 -- \
            'abs(impacts - 82) <= 1' 'hits == 1 and chosen_hit == 1' || fail=1
    fi

    # issue 10 item 2: the two documented routes to a measured pulse cut the same hit the same way
    # (one code path, reb_pulse_select): `pulse select` to a file read back by `paper --pulse`, and
    # `paper --recording`, give the same base pulse, sample for sample (base_pulse.mat: every
    # double as used), and the same numbers
    "$cli" pulse select "$rec" --fs 25600 -o "$tmp/sel.mat" >/dev/null 2>"$tmp/e" || bad "pulse select: $(cat "$tmp/e")"
    "$cli" paper -o "$tmp/viafile" --pulse "$tmp/sel.mat" >/dev/null 2>"$tmp/e" || bad "paper --pulse: $(cat "$tmp/e")"
    if [ -s "$tmp/viafile/base_pulse.mat" ] && [ -s "$tmp/meas/base_pulse.mat" ]; then
        /usr/bin/python3 - "$tmp/sel.mat" "$tmp/viafile" "$tmp/meas" <<'PYEOF' || bad "the two routes give different pulses or numbers"
import json, re, sys
import numpy as np
from scipy.io import loadmat
sel, a, b = sys.argv[1:]
cut = loadmat(sel)["pulse"].ravel()
pa, pb = (loadmat(d + "/base_pulse.mat")["pulse"].ravel() for d in (a, b))
ok = pa.shape == pb.shape and np.array_equal(pa, pb)            # the same samples, bit for bit
ok &= len(pa) == round(len(cut) * 25000 / 25600)                  # the cut at 25.6 kHz, resampled
ok &= abs(np.sum(pa**2) / 25000 / (np.sum(cut**2) / 25600) - 1) < 0.01  # the same energy: the same hit
num = lambda d: re.search(r"^Machine-readable: `(.*)`$", open(d + "/report.md").read(), re.M).group(1)
strip = lambda t: re.sub(r" hits=\S+ chosen_hit=\S+", "", t)
ok &= strip(num(a)) == strip(num(b))
sa, sb = (json.load(open(d + "/summary.json")) for d in (a, b))
sa.pop("signal"), sb.pop("signal")
ok &= sa == sb
print("routes: %d / %d samples, cut %d, equal %s" % (len(pa), len(pb), len(cut), ok))
sys.exit(0 if ok else 1)
PYEOF
    fi
else
    echo "note: $rec absent, measured-recording case not run"
fi

# issue 10 item 1: a multi-row .npy (time, force, response) is refused without --channel (it took
# the force row silently); --channel 1 is the response; the force row (a hit whose impulse lies
# before the first onset the detector sees, leaving 0.2 s of sensor tail) and a hit cut before it
# decays are loud warnings on stderr and in the report
npy="$data/measurements_2.npy"
if [ -f "$npy" ] && [ -f "$rec" ]; then
    if "$cli" paper -o "$tmp/npy" --recording "$npy" >"$tmp/o" 2>"$tmp/e"; then bad "multi-row .npy without --channel accepted"; fi
    [ "$(wc -l <"$tmp/e")" -eq 1 ] && grep -q "measurements_2.npy holds 2 channels: choose one with --channel" "$tmp/e" \
        || bad "multi-row .npy: message ($(cat "$tmp/e"))"
    [ -e "$tmp/npy" ] && bad "multi-row .npy refused but $tmp/npy written"
    "$cli" paper -o "$tmp/npy1" --recording "$npy" --channel 1 >/dev/null 2>"$tmp/e" || bad "--channel 1: $(cat "$tmp/e")"
    [ -s "$tmp/e" ] && bad "--channel 1 (the response) warned: $(cat "$tmp/e")"
    # issue 10 item 5: Fig. 14 zooms on the real pulse's dominant resonance (the 3.67 and 4.13 kHz
    # modes of the pyFRF structure, PROVENANCE.md), not on a fixed 1000-2800 Hz
    zoom_has "$tmp/npy1" 3669 4128 && ! zoom_has "$tmp/npy1" 1850 || bad "Fig. 14 zoom misses the 3.7/4.1 kHz modes"
    "$cli" paper -o "$tmp/npy0" --recording "$npy" --channel 0 >/dev/null 2>"$tmp/e" || bad "--channel 0: $(cat "$tmp/e")"
    grep -q "^rebsim paper: warning: base pulse: the chosen hit 1 uses 11.7 % of the range" "$tmp/e" \
        || bad "the force row is not warned about: $(cat "$tmp/e")"
    grep -q "^## WARNING: a poor base pulse" "$tmp/npy0/report.md" && grep -q "uses 11.7 % of the range" "$tmp/npy0/report.md" \
        && grep -q "WARNING: a poor base" "$tmp/npy0/report.html" || bad "the force row: no warning in the report"
    # a recording that ends 0.3 s into a hit that rings for 0.79 s: 0.5 s of noise at the level of
    # its pre-trigger samples (so that the noise floor is known), then the hit's first 0.3 s
    /usr/bin/python3 -c "
import numpy as np, sys
x = np.fromfile(sys.argv[1], '<f4').astype(float)
q = np.random.default_rng(7).normal(x[:20].mean(), x[:20].std(), 12800)
np.concatenate([q, x[:7680]]).astype('<f4').tofile(sys.argv[2])" "$rec" "$tmp/short.f32"
    "$cli" paper -o "$tmp/short" --recording "$tmp/short.f32" --fs-in 25600 >/dev/null 2>"$tmp/e" || bad "short: $(cat "$tmp/e")"
    grep -q "warning: base pulse: the chosen hit 1 has not decayed .* by the end of the recording at 0.8000 s" "$tmp/e" \
        || bad "an undecayed hit is not warned about: $(cat "$tmp/e")"
    grep -q "has not decayed" "$tmp/short/report.md" || bad "an undecayed hit: no warning in the report"
fi

[ $fail -eq 0 ] && echo "cli_paper: all checks passed"
exit $fail
