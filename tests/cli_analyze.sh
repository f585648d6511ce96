#!/bin/sh
# rebsim analyze: a generate folder (markers, speed, order found by themselves), explicit speed
# sources, the paper's conclusion in summary.json, CWRU when present, the result formats read back
# with python3-h5py, scipy.io.loadmat and numpy.load, the folder's recorded pulse, what is said
# when speed information is missing, and bad input (one line, exit != 0, nothing written).
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_analyze
. "$(dirname "$0")/support/cli_scratch.sh"
have_py=0
command -v python3 >/dev/null 2>&1 && have_py=1
[ $have_py -eq 1 ] || oracle_missing python3
# pycheck FILE EXPR: evaluate a Python expression on the parsed JSON `s`
pycheck() {
    [ $have_py -eq 1 ] || return 0
    python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if eval(sys.argv[2]) else 1)' "$1" "$2"
}

"$cli" generate -o "$tmp/gen" >/dev/null 2>"$tmp/e" || { echo "generate failed: $(cat "$tmp/e")"; exit 1; }

# 1. the generate folder: every marker set and the summary
"$cli" analyze "$tmp/gen" --format csv -o "$tmp/a1" >"$tmp/o" 2>"$tmp/e" || bad "folder exit: $(cat "$tmp/e")"
for f in spectrum envelope envelope_spectrum mask markers_pregenerated markers_shaft markers_bearing \
    speed_pregenerated order_spectrum_pregenerated order_spectrum_shaft order_spectrum_bearing \
    order_signal_bearing; do
    [ -s "$tmp/a1/$f.csv" ] || bad "folder: $f.csv missing"
done
[ -s "$tmp/a1/summary.json" ] || bad "folder: summary.json missing"
head -1 "$tmp/a1/spectrum.csv" | grep -q '^f_hz,amplitude$' || bad "spectrum.csv header"
head -1 "$tmp/a1/order_spectrum_shaft.csv" | grep -q '^order,amplitude$' || bad "order spectrum header"
S="$tmp/a1/summary.json"
pycheck "$S" 's["fault_order"] == 4.88' || bad "order not taken from meta.json"
pycheck "$S" 's["marker_sets"]["pregenerated"]["markers"] == 82' || bad "pre-generated marker count"
pycheck "$S" 's["marker_sets"]["shaft"]["markers"] == 16' || bad "shaft marker count"
pycheck "$S" 'abs(s["marker_sets"]["bearing"]["markers"] - 80) <= 2' || bad "bearing marker count"
# the paper's conclusion: pre-generated markers keep the fault order's harmonics sharp, the
# reconstructed ones smear them more with each harmonic (mean over 3x-5x at least 0.15 lower;
# with the FRF amplitude law of the built-in pulse the 1x lines of all three sets lie near the
# 0.95 its sidebands allow, so 1x alone does not rank them: tests/test_order.c)
pycheck "$S" 'abs(s["marker_sets"]["pregenerated"]["fault_orders"][0]["peak_order"] - 4.88) <= s["marker_sets"]["pregenerated"]["order_bin"]' \
    || bad "pre-generated peak not at 4.88"
pycheck "$S" 'all(len(s["marker_sets"][k]["fault_orders"]) == 5 and all(L["above_floor"] for L in s["marker_sets"][k]["fault_orders"]) for k in ("pregenerated", "shaft", "bearing"))' \
    || bad "not five harmonics above the noise floor per marker set"
pycheck "$S" 'all(sum(L["sharpness"] for L in s["marker_sets"][k]["fault_orders"][2:5]) / 3 < sum(L["sharpness"] for L in s["marker_sets"]["pregenerated"]["fault_orders"][2:5]) / 3 - 0.15 for k in ("shaft", "bearing")) and s["marker_sets"]["pregenerated"]["fault_orders"][0]["sharpness"] > s["envelope"]["fault_lines"][0]["sharpness"] + 0.2' \
    || bad "reconstructed markers not smeared at 3x-5x"
# the smeared Hz envelope line does not stand above its noise floor: flagged (without a note)
pycheck "$S" 's["envelope"]["fault_lines"][0]["above_floor"] is False and not any("no fault line" in n for n in s["notes"])' \
    || bad "Hz envelope line not flagged below the noise floor"
# pre-generated markers are the rounded impact starts: within half a sample of the impact times
pycheck "$S" 's["marker_sets"]["pregenerated"]["timing_max_error_s"] <= 0.5 / 25000 + 1e-12' || bad "pre-generated timing"
pycheck "$S" 's["mask"]["correlation_db"] > 0.9' || bad "mask correlation"
# Sec. 3.1.1: the mean impact period 0.0123 s and the mask resolution 1 / period (the paper's 82 Hz)
pycheck "$S" 'abs(s["mask"]["period_s"] - 0.0123) < 5e-5 and abs(s["mask"]["resolution_hz"] * s["mask"]["period_s"] - 1) < 0.005' \
    || bad "mask period and resolution"
pycheck "$S" 'len(s["sharpness_definition"]) > 50' || bad "summary lacks the sharpness definition"

# 2. explicit sources on the bare files
"$cli" analyze "$tmp/gen/signal.wav" --speed "$tmp/gen/speed.wav" --order 4.88 -o "$tmp/a2" --quiet --brief --format csv \
    >"$tmp/o" 2>"$tmp/e" || bad "--speed exit: $(cat "$tmp/e")"
[ -s "$tmp/o" ] && bad "--quiet printed"
"$cli" analyze "$tmp/gen" --brief --format csv -o "$tmp/a2b" >/dev/null 2>"$tmp/e" || bad "--brief exit: $(cat "$tmp/e")"
[ -e "$tmp/a2b/envelope.csv" ] && bad "--brief wrote envelope.csv"
[ -e "$tmp/a2b/order_signal_shaft.csv" ] && bad "--brief wrote order signals"
[ -s "$tmp/a2b/order_spectrum_shaft.csv" ] || bad "--brief lacks order spectra"
[ -s "$tmp/a2/markers_bearing.csv" ] || bad "--speed: no bearing markers"
[ -e "$tmp/a2/markers_pregenerated.csv" ] && bad "--speed: unexpected pre-generated markers"
"$cli" analyze "$tmp/gen/signal.wav" --markers "$tmp/gen/marker.wav" --order 4.88 --brief -o "$tmp/a3" >/dev/null 2>"$tmp/e" \
    || bad "--markers exit: $(cat "$tmp/e")"
pycheck "$tmp/a3/summary.json" 's["marker_sets"]["pregenerated"]["markers"] == 82' || bad "--markers count"
"$cli" analyze "$tmp/gen/signal.wav" --rpm 1000 --bearing 6205 --fault outer --brief -o "$tmp/a4" >/dev/null 2>"$tmp/e" \
    || bad "--rpm --bearing exit: $(cat "$tmp/e")"
pycheck "$tmp/a4/summary.json" 'abs(s["fault_order"] - 3.5848) < 1e-3' || bad "--bearing order"
# a tacho: one 20 % pulse per revolution at 1000 rpm, as a one-column CSV at 25 kHz
awk 'BEGIN { print "tacho"; for (i = 0; i < 25000; i++) { a = i / 25000 * 1000 / 60; f = a - int(a); print (f < 0.2 ? 5 : 0) } }' \
    >"$tmp/tacho.csv"
"$cli" analyze "$tmp/gen/signal.wav" --tacho "$tmp/tacho.csv" --order 4.88 --brief -o "$tmp/a5" >/dev/null 2>"$tmp/e" \
    || bad "--tacho exit: $(cat "$tmp/e")"
pycheck "$tmp/a5/summary.json" 's["marker_sets"]["tacho"]["markers"] == 16' || bad "tacho markers"
pycheck "$tmp/a5/summary.json" 'abs(s["mean_shaft_hz"] - 1000 / 60) < 1e-6' || bad "tacho speed"

# 3. real data (CWRU 130: outer race, 12 kHz, 1796 rpm): the BPFO line within 1 %
mat="${REB_DATA_DIR:-}/cwru/130.mat"
if [ -f "$mat" ]; then
    "$cli" analyze "$mat" --fs 12000 --variable X130_DE_time --rpm 1796 --bearing 6205 --fault outer \
        --brief -o "$tmp/cw" >/dev/null 2>"$tmp/e" || bad "CWRU exit: $(cat "$tmp/e")"
    pycheck "$tmp/cw/summary.json" 'abs(s["envelope"]["strongest_hz"] / (3.5848 * 1796 / 60) - 1) < 0.01' \
        || bad "CWRU 130: strongest envelope line not at BPFO"
    # the rpm stored in the file (X105RPM = 1797): inner race, BPFI 5.4152 x 1797/60 = 162.2 Hz
    "$cli" analyze "${REB_DATA_DIR}/cwru/105.mat" --fs 12000 --variable X105_DE_time --bearing 6205 \
        --fault inner --brief -o "$tmp/cw105" >/dev/null 2>"$tmp/e" || bad "CWRU 105 exit: $(cat "$tmp/e")"
    pycheck "$tmp/cw105/summary.json" 's["rpm"] == 1797 and s["rpm_source"] == "X105RPM"' || bad "CWRU 105 rpm from file"
    pycheck "$tmp/cw105/summary.json" 'abs(s["envelope"]["fault_lines"][0]["peak_hz"] / (5.4152 * 1797 / 60) - 1) < 0.01' \
        || bad "CWRU 105: BPFI line"
    # issue 10 item 8: the choice the library asks for names the option
    if "$cli" analyze "${REB_DATA_DIR}/cwru/105.mat" --fs 12000 -o "$tmp/cwnv" >/dev/null 2>"$tmp/e"; then bad "CWRU without --variable accepted"; fi
    grep -q "several arrays (X105_DE_time, X105_FE_time.*): choose one by name with --variable$" "$tmp/e" \
        || bad "CWRU without --variable: message ($(cat "$tmp/e"))"
else
    echo "skipped CWRU part: $mat not found"
fi
# issue 10 item 1: a multi-row .npy (time, force, response) is refused without --channel
npy="${REB_DATA_DIR}/impact-pyfrf/measurements_2.npy"
if [ -f "$npy" ]; then
    if "$cli" analyze "$npy" -o "$tmp/npy" >/dev/null 2>"$tmp/e"; then bad "multi-row .npy without --channel accepted"; fi
    [ "$(wc -l <"$tmp/e")" -eq 1 ] && grep -q "holds 2 channels: choose one with --channel N" "$tmp/e" \
        || bad "multi-row .npy: message ($(cat "$tmp/e"))"
    "$cli" analyze "$npy" --channel 1 -o "$tmp/npy" --quiet 2>/dev/null || bad "multi-row .npy with --channel 1"
fi

# 4. envelope and spectrum options, with numbers (derivations in tests/test_envelope.c and
# test_spectrum.c): AM test signals x = (1 + m cos 2 pi fm t) sin 2 pi fc t at 25 kHz as CSV;
# 25206 samples put fm = 81.33 Hz on bin 82 (rectangular window needs no scalloping correction);
# --fft-exact keeps all of them (else the record is cut to 25200 = 2^4 3^2 5^2 7 samples).
am() { # N, then fc fm m triples
    awk -v n="$1" -v args="$*" 'BEGIN { split(args, a, " "); print "x"; pi = 3.14159265358979
        for (i = 0; i < n; i++) { t = i / 25000; x = 0
            for (k = 2; k + 2 <= length(a); k += 3) x += (1 + a[k+2] * cos(2 * pi * a[k+1] * t)) * sin(2 * pi * a[k] * t)
            printf "%.10g\n", x } }'
}
am 25206 6000 81.33 0.4 >"$tmp/am1.csv"
am 25000 6000 81.33 0.4 >"$tmp/am1s.csv"
am 25206 6000 81.33 0.4 10500 123.4 0.5 >"$tmp/am2.csv"
line='s["envelope"]["fault_lines"][0]'
run_am() { # OUT FILE options...: fault frequency 4.88 x 1000/60 = 81.33 Hz
    o="$1"; f="$2"; shift 2
    "$cli" analyze "$tmp/$f" --fs 25000 --rpm 1000 --order 4.88 --brief --quiet --format csv --fft-exact "$@" -o "$tmp/$o" 2>"$tmp/e" \
        || bad "$o: $(cat "$tmp/e")"
}
run_am am_mag am1.csv
pycheck "$tmp/am_mag/summary.json" "abs($line[\"peak_hz\"] - 81.3298) < 1e-3 and abs($line[\"amplitude\"] / 0.4 - 1) < 0.02" \
    || bad "AM magnitude envelope line (0.4 at 81.33 Hz)"
run_am am_sq am1.csv --squared
pycheck "$tmp/am_sq/summary.json" "abs($line[\"amplitude\"] / 0.8 - 1) < 0.02 and abs(s[\"envelope\"][\"fault_lines\"][1][\"amplitude\"] / 0.08 - 1) < 0.02" \
    || bad "--squared: lines 2m = 0.8 at fm and m^2/2 = 0.08 at 2 fm"
run_am am_ft am1s.csv --window flattop
pycheck "$tmp/am_ft/summary.json" "$line[\"peak_hz\"] == 81 and abs($line[\"amplitude\"] / 0.4 - 1) < 0.02" \
    || bad "--window flattop: 0.4 read 0.33 bin off a bin"
run_am am_rect am1s.csv
pycheck "$tmp/am_rect/summary.json" "$line[\"amplitude\"] < 0.9 * 0.4" || bad "rectangular window off-bin: no scalloping loss"
run_am am_bp am2.csv --hp 4000 --band-hi 8000
# 0.388377: 0.4 times the band's and the envelope low-pass's filtfilt gains (test_envelope.c)
pycheck "$tmp/am_bp/summary.json" "abs($line[\"amplitude\"] / 0.388377 - 1) < 0.02" || bad "--band-hi: kept line"
if [ $have_py -eq 1 ]; then
    python3 -c 'import csv,sys; r=[(float(a),float(b)) for a,b in list(csv.reader(open(sys.argv[1])))[1:]]
v=max(b for a,b in r if 120<=a<=127); sys.exit(0 if v < 0.02 else 1)' "$tmp/am_bp/envelope_spectrum.csv" \
        || bad "--band-hi: the 10.5 kHz band's 123.4 Hz line not rejected"
fi
run_am am_w am2.csv --welch 1000
# Hann segments of 1000 samples (25 Hz bins): both carriers lie on bins and read amplitude 1
if [ $have_py -eq 1 ]; then
    python3 -c 'import csv,sys; r={float(a):float(b) for a,b in list(csv.reader(open(sys.argv[1])))[1:]}
sys.exit(0 if len(r) == 501 and all(abs(r[f] - 1) < 0.02 for f in (6000.0, 10500.0)) else 1)' "$tmp/am_w/spectrum_welch.csv" \
        || bad "--welch: carriers not at amplitude 1"
fi
pycheck "$tmp/am_w/summary.json" 's["welch"]["segments"] == 49 and s["welch"]["bin_hz"] == 25' || bad "--welch summary"

# 5. result formats: the default is results.h5 beside summary.json; h5, mat and npy hold the CSV
# files' values bit for bit (read back with Debian's python3-h5py, scipy.io.loadmat, numpy.load)
"$cli" analyze "$tmp/gen" -o "$tmp/f_h5" --quiet 2>"$tmp/e" || bad "default format exit: $(cat "$tmp/e")"
[ -s "$tmp/f_h5/results.h5" ] && [ -s "$tmp/f_h5/summary.json" ] || bad "default format: results.h5 and summary.json"
ls "$tmp/f_h5" | grep -q '\.csv$' && bad "default format wrote CSV files"
for f in mat npy; do
    "$cli" analyze "$tmp/gen" --format $f -o "$tmp/f_$f" --quiet 2>"$tmp/e" || bad "--format $f exit: $(cat "$tmp/e")"
done
[ -s "$tmp/f_mat/results.mat" ] || bad "--format mat: results.mat"
[ -s "$tmp/f_npy/results_index.json" ] && [ -s "$tmp/f_npy/order_spectrum_shaft.npy" ] || bad "--format npy files"
PY=/usr/bin/python3
if [ -x "$PY" ]; then
    "$PY" "$(dirname "$0")/support/analyze_formats.py" "$tmp/a1" "$tmp/f_h5" "$tmp/f_mat" "$tmp/f_npy" >"$tmp/o" 2>&1
    r=$?
    [ $r -eq 77 ] && cat "$tmp/o"
    [ $r -eq 0 ] || [ $r -eq 77 ] || bad "formats differ: $(cat "$tmp/o")"
else
    oracle_missing "$PY"
fi
# the same numbers at 1 and 2 threads, and in summary.json of every format
"$cli" analyze "$tmp/gen" --format csv --threads 1 -o "$tmp/t1" --quiet 2>/dev/null || bad "--threads 1 exit"
for f in spectrum envelope envelope_spectrum order_spectrum_shaft order_signal_bearing; do
    cmp -s "$tmp/t1/$f.csv" "$tmp/a1/$f.csv" || bad "--threads 1 and the default differ in $f.csv"
done
# 30 s (40 MB of arrays: the readers' blocks on huge pages, src/core/bigmem.c): the CSV run, and
# the results do not depend on the thread count
"$cli" generate --duration 30 -o "$tmp/g30" --quiet 2>/dev/null || bad "generate 30 s"
"$cli" analyze "$tmp/g30" --format csv --brief -o "$tmp/h1" --quiet 2>"$tmp/e" || bad "30 s exit: $(cat "$tmp/e")"
# the whole results.h5 (no timestamps, tables in a fixed order) is the same bytes at 1 and 2 threads
"$cli" analyze "$tmp/g30" --threads 1 -o "$tmp/h3" --quiet 2>/dev/null || bad "30 s --threads 1 exit"
"$cli" analyze "$tmp/g30" --threads 2 -o "$tmp/h4" --quiet 2>/dev/null || bad "30 s --threads 2 exit"
cmp -s "$tmp/h3/results.h5" "$tmp/h4/results.h5" || bad "results.h5 differs between 1 and 2 threads"
cmp -s "$tmp/h3/summary.json" "$tmp/h4/summary.json" || bad "summary.json differs between 1 and 2 threads"
rm -rf "$tmp/g30" "$tmp/h1" "$tmp/h2" "$tmp/h3" "$tmp/h4"
pycheck "$tmp/f_h5/summary.json" 'all(t["n"] > 0 for t in s["transforms"])' || bad "summary.json lacks the planned lengths"
pycheck "$tmp/f_h5/summary.json" 'all(all(int(p.split("^")[0]) <= 7 for p in t["factors"].split(" x ")) for t in s["transforms"] if t["what"] != "mask")' \
    || bad "a planned length with a prime factor above 7"

# 6. a folder made with generate --pulse FILE: the recorded pulse gives the mask (issue 10 item 3);
# changed or gone, it is said on stderr and there is no mask (the rest still runs)
"$cli" pulse builtin -o "$tmp/p.wav" >/dev/null 2>&1 || bad "pulse builtin"
"$cli" generate --pulse "$tmp/p.wav" -o "$tmp/gp" --quiet 2>"$tmp/e" || bad "generate --pulse: $(cat "$tmp/e")"
"$cli" analyze "$tmp/gp" --format csv --brief -o "$tmp/ap" --quiet 2>"$tmp/e" || bad "folder with --pulse: $(cat "$tmp/e")"
[ -s "$tmp/ap/mask.csv" ] || bad "folder made with --pulse FILE: no mask.csv"
pycheck "$tmp/ap/summary.json" 'abs(s["mask"]["period_s"] - 0.0123) < 5e-5 and s["mask"]["correlation_db"] > 0.9' \
    || bad "folder made with --pulse FILE: mask numbers"
printf 'x' >>"$tmp/p.wav"
"$cli" analyze "$tmp/gp" --format csv --brief -o "$tmp/ap2" --quiet 2>"$tmp/e" || bad "changed pulse: exit $(cat "$tmp/e")"
grep -q "warning: .*changed.*--pulse" "$tmp/e" || bad "changed pulse: no warning ($(cat "$tmp/e"))"
[ -e "$tmp/ap2/mask.csv" ] && bad "changed pulse: a mask was made"
rm -f "$tmp/p.wav"
"$cli" analyze "$tmp/gp" --format csv --brief -o "$tmp/ap3" --quiet 2>"$tmp/e" || bad "missing pulse: exit $(cat "$tmp/e")"
grep -q "warning: .*cannot be read" "$tmp/e" || bad "missing pulse: no warning ($(cat "$tmp/e"))"

# 7. no speed information: what is skipped and why is said on stderr (issue 10 item 4); a fault
# order without speed information is refused with one line naming the options
"$cli" analyze "$tmp/gen/signal.wav" -o "$tmp/ns" --quiet 2>"$tmp/e" || bad "no speed: exit $(cat "$tmp/e")"
grep -q "note: order tracking skipped: no speed information" "$tmp/e" || bad "no speed: not said ($(cat "$tmp/e"))"
grep -q "note: fault lines skipped: no fault order" "$tmp/e" || bad "no order: not said"
pycheck "$tmp/ns/summary.json" 's["marker_sets"] == {} and len(s["notes"]) >= 2' || bad "no speed: summary notes"
if "$cli" analyze "$tmp/gen/signal.wav" --order 4.88 -o "$tmp/ns2" >"$tmp/o" 2>"$tmp/e"; then bad "--order without speed accepted"; fi
[ "$(wc -l <"$tmp/e")" -eq 1 ] && grep -q -- "--order needs speed information.*--markers, --tacho, --speed or --rpm" "$tmp/e" \
    || bad "--order without speed: message ($(cat "$tmp/e"))"
[ -e "$tmp/ns2" ] && bad "--order without speed: output written"

"$cli" analyze --help >"$tmp/o" || bad "help exit"
for o in markers marker-order tacho tacho-threshold tacho-hysteresis tacho-ppr tacho-falling speed \
    speed-unit rpm impacts order bearing fault harmonics tol hp band-hi lp filter-order squared window \
    pulse bands mask-floor spc interp map antialias output brief quiet fs variable channel welch plot \
    format threads fft-exact; do
    grep -q -- "--$o" "$tmp/o" || bad "help lacks --$o"
done

# 7b. the speed from the vibration (issue 13): no tacho, the folder's speed.wav as the truth only
"$cli" analyze "$tmp/gen" --speed-from-vibration --rpm-range 500,1500 --brief -o "$tmp/tl" >"$tmp/o" 2>"$tmp/e" \
    || bad "--speed-from-vibration exit: $(cat "$tmp/e")"
S="$tmp/tl/summary.json"
pycheck "$S" 'sorted(s["marker_sets"]) == ["vibration_bearing", "vibration_shaft"] and s["mean_shaft_source"] == "vibration"' \
    || bad "--speed-from-vibration: marker sets $(grep -o '"vibration[a-z_]*"' "$S" | sort -u | tr '\n' ' ')"
pycheck "$S" 's["tacholess"]["rms_error_pct"] < 1.0 and s["tacholess"]["order"] == 4.88' \
    || bad "--speed-from-vibration: not within 1 % RMS of the true speed"
pycheck "$S" 'all(abs(s["marker_sets"][k]["fault_orders"][0]["peak_order"] - 4.88) <= s["marker_sets"][k]["order_bin"] for k in ("vibration_shaft", "vibration_bearing"))' \
    || bad "--speed-from-vibration: BPFO not within one order bin"
pycheck "$S" 's["marker_sets"]["vibration_shaft"]["markers"] == 16' || bad "--speed-from-vibration: shaft markers"

# 8. bad input: non-zero exit, one line "rebsim analyze: error: ...", nothing written
printf 't_s\n0.1\n0.3\n0.2\n' >"$tmp/decreasing.csv"
printf 't_s\n0.1\n' >"$tmp/one.csv"
: >"$tmp/empty.csv"
printf 'x\n1\n2\nnan\n3\n4\n5\n' >"$tmp/nan.csv"
printf 'hz\n16\n16\n16\n' >"$tmp/short_speed.csv"
n=0
expect_error() {
    n=$((n + 1))
    if "$cli" analyze "$@" -o "$tmp/bad$n" >"$tmp/o" 2>"$tmp/e"; then bad "accepted: $*"; return; fi
    [ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "not one line for: $* ($(cat "$tmp/e"))"
    grep -q '^rebsim analyze: error: ' "$tmp/e" || bad "no prefix for: $* ($(cat "$tmp/e"))"
    [ -e "$tmp/bad$n" ] && bad "output written for: $*"
}
sig="$tmp/gen/signal.wav"
expect_error "$sig" --markers "$tmp/decreasing.csv" --order 4.88
expect_error "$sig" --markers "$tmp/one.csv" --order 4.88
expect_error "$sig" --hp 12500 --rpm 1000
expect_error "$sig" --lp 20000
expect_error "$sig" --band-hi 1000
expect_error "$tmp/empty.csv" --fs 1000
expect_error "$tmp/nan.csv" --fs 1000
expect_error "$sig" --speed "$tmp/short_speed.csv"
expect_error "$sig" --rpm -5
expect_error "$sig" --rpm 1000 --speed "$tmp/gen/speed.wav"
expect_error "$sig" --order 4.88 --bearing 6205 --fault outer
expect_error "$sig" --bearing 6205
expect_error "$sig" --bearing 9999 --fault outer
expect_error "$sig" --window triangle
expect_error "$sig" --welch 30000
expect_error "$sig" --welch 0x
printf 'x\n1e300\n-1e300\n1e300\n-1e300\n1e300\n' >"$tmp/huge.csv"
expect_error "$tmp/huge.csv" --fs 1000 --hp 0 --lp 0
printf 't_s\n0.1\n0.1\n0.3\n' >"$tmp/repeated.csv"
expect_error "$sig" --markers "$tmp/repeated.csv" --order 4.88
expect_error "$sig" --rpm 1000 --spc 2
expect_error "$sig" --frobnicate
# out-of-range bands and tolerances are refused naming the option (issue 14 item 9)
expect_error "$sig" --rpm 1000 --bands -1,5000
grep -q -- "--bands" "$tmp/e" || bad "--bands -1,5000: message does not name --bands"
expect_error "$sig" --rpm 1000 --bands 1000,20000
expect_error "$sig" --rpm 1000 --order 4.88 --tol 1e308
grep -q -- "--tol" "$tmp/e" || bad "--tol 1e308: message does not name --tol"
expect_error "$sig" --rpm 1000 --spc 331
grep -q -- "--spc.*prime factor above 7" "$tmp/e" || bad "--spc 331: message"
expect_error "$sig" --rpm 1000 --welch 997
expect_error "$sig" --format xls
expect_error "$tmp/gen" --speed-from-vibration
grep -q -- "--rpm-range" "$tmp/e" || bad "--speed-from-vibration without a range: message does not name --rpm-range"
expect_error "$tmp/gen" --speed-from-vibration --rpm-range 500,1500 --track-harmonics 0
grep -q -- "--track-harmonics" "$tmp/e" || bad "--track-harmonics 0: message does not name the option"
expect_error "$sig" --speed-from-vibration --rpm-range 500,1500
expect_error "$tmp/missing.wav"
# a generate folder's files are read ahead on two threads: a bad speed, marker or signal file is still
# refused as when read one after the other (one line naming the file and what is wrong, in the same
# order of checks: the signal first), nothing written
"$cli" generate --fs 20000 -o "$tmp/gen20" --quiet || bad "generate --fs 20000"
for what in speed_cut speed_rate marker_gone signal_cut both_cut; do
    d="$tmp/badgen_$what"
    cp -r "$tmp/gen" "$d"
    case $what in
    speed_cut) head -c 30000 "$tmp/gen/speed.wav" >"$d/speed.wav"; want="speed: $d/speed.wav: truncated" ;;
    speed_rate) cp "$tmp/gen20/speed.wav" "$d/speed.wav"; want="speed: $d/speed.wav: the file is sampled at 20000 Hz but 25000 Hz" ;;
    marker_gone) rm "$d/marker.wav"; want="marker file: cannot open '$d/marker.wav'" ;;
    signal_cut) head -c 30000 "$tmp/gen/signal.wav" >"$d/signal.wav"; want="signal: $d/signal.wav: truncated" ;;
    both_cut) head -c 30000 "$tmp/gen/signal.wav" >"$d/signal.wav"; head -c 30000 "$tmp/gen/speed.wav" >"$d/speed.wav"
        want="signal: $d/signal.wav: truncated" ;;
    esac
    expect_error "$d"
    grep -qF "rebsim analyze: error: $want" "$tmp/e" || bad "folder with $what: message '$(cat "$tmp/e")', expected '$want'"
done
if "$cli" analyze "$sig" >"$tmp/o" 2>"$tmp/e"; then bad "accepted without -o"; fi
exit $fail
