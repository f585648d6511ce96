#!/bin/sh
# rebsim diagnose on real records (../shared/data/cwru, drive-end channel X<n>_DE_time, rpm from
# X<n>RPM, SKF 6205): 130 and 135 outer race, 105 and 109 inner race, 97 (48 kHz normal baseline) no
# fault found, each with the kurtogram band (the default), the fixed band, and pre-whitening with
# the kurtogram band; 118 (ball, the
# hard case) is run and reported, not judged. On generated folders (the bearing, markers and speed
# from meta.json, the paper's speed fluctuation, 0 dB): each of the four fault classes. rebsim
# analyze --band auto on the paper's case at constant speed demodulates the pulse's 6.3 kHz mode and
# records the band; --prewhiten is recorded. Figures, summary.json, bad input.
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_diagnose
. "$(dirname "$0")/support/figure_test.sh"
# jget FILE EXPR: a value of summary.json (s) printed by python
jget() { python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }

# ---- generated folders: one per fault class
for fault in outer inner ball cage; do
    "$cli" generate --bearing 6205 --fault "$fault" --snr 0 --duration 2 --seed 5 --noise-seed 6 --quiet \
        -o "$tmp/g_$fault" || bad "generate $fault"
    "$cli" diagnose "$tmp/g_$fault" -o "$tmp/d_$fault" >"$tmp/o" 2>"$tmp/e" || bad "diagnose $fault: $(cat "$tmp/e")"
    [ -s "$tmp/e" ] && bad "diagnose $fault printed to stderr: $(cat "$tmp/e")"
    v=$(jget "$tmp/d_$fault/summary.json" 's["diagnosis"]["verdict"]')
    [ "$v" = "$fault" ] || bad "generated $fault: verdict $v ($(cat "$tmp/o"))"
    sp=$(jget "$tmp/d_$fault/summary.json" 's["diagnosis"]["spectrum"]')
    [ "$sp" = pregenerated ] || bad "generated $fault: primary spectrum $sp, expected the pre-generated markers'"
    echo "generated $fault: $(cat "$tmp/o")"
done
grep -q '^rebsim diagnose: cage: score ' "$tmp/o" || bad "human line: $(cat "$tmp/o")"
# a folder with the bearing named again: --bearing gives the classes, the folder's markers keep its fault order
"$cli" diagnose "$tmp/g_inner" --bearing 6205 -o "$tmp/d_inner2" >"$tmp/o" 2>"$tmp/e" || bad "folder + --bearing: $(cat "$tmp/e")"
[ "$(jget "$tmp/d_inner2/summary.json" 's["diagnosis"]["verdict"]')" = inner ] || bad "folder + --bearing: $(cat "$tmp/o")"
jget "$tmp/d_cage/summary.json" 's["bearing"]' | grep -q 6205 || bad "bearing not recorded"

# the same signal file with its speed array (shaft markers' order spectrum) and with --plot
g="$tmp/g_outer"
"$cli" diagnose "$g/signal.wav" --speed "$g/speed.wav" --bearing 6205 --plot -o "$tmp/ds" >"$tmp/o" 2>"$tmp/e" \
    || bad "--speed: $(cat "$tmp/e")"
[ "$(jget "$tmp/ds/summary.json" 's["diagnosis"]["spectrum"]')" = shaft ] || bad "--speed: not the shaft set's spectrum"
[ "$(jget "$tmp/ds/summary.json" 's["diagnosis"]["verdict"]')" = outer ] || bad "--speed: $(cat "$tmp/o")"
for f in results.h5 summary.json plot_diagnosis.png plot_diagnosis.svg plot_kurtogram.png plot_kurtogram.svg; do
    [ -f "$tmp/ds/$f" ] || bad "--plot: missing $f"
done
python3 "$PNG_CHECK_DIR/png_check.py" "$tmp/ds/plot_diagnosis:1500" "$tmp/ds/plot_kurtogram:700" || bad "figure check"
python3 - "$tmp/ds/summary.json" <<'PY' || bad "summary.json diagnosis"
import json, sys
s = json.load(open(sys.argv[1]))
d = s["diagnosis"]
assert d["axis"] == "order" and set(d["scores"]) == {"outer", "inner", "ball", "cage"}, d["scores"]
assert d["threshold"] > 2 and d["scores"]["outer"] > d["threshold"], d
assert abs(d["classes"]["outer"]["f1_order"] - 3.5848) < 1e-3, d["classes"]["outer"]
assert s["verdict_line"].startswith("rebsim diagnose: outer race: score"), s["verdict_line"]
assert d["shaft_hz"] == s["mean_shaft_hz"] and d["classes"] == s["marker_sets"]["shaft"]["diagnosis"]["classes"], d
assert s["band"]["selection"] == "kurtogram" and s["band"]["criterion"] == "envelope", s["band"]
# every place the analysis diagnosed is in the summary: the envelope spectrum and the shaft set
assert "classes" in s["envelope"]["diagnosis"] and "classes" in s["marker_sets"]["shaft"]["diagnosis"]
PY

# ---- CWRU
cwru="${REB_DATA_DIR:-../shared/data}/cwru"
if [ -f "$cwru/130.mat" ]; then
    for rec in 130:12000:outer 135:48000:outer 105:12000:inner 109:48000:inner 097:48000:none 118:12000:; do
        n=${rec%%:*}; rest=${rec#*:}; fs=${rest%%:*}; want=${rest#*:}
        file="$cwru/$(echo "$n" | sed 's/^0*//').mat"
        for band in auto fixed prewhiten; do
            out="$tmp/c$n$band"
            if [ "$band" = prewhiten ]; then set -- --prewhiten; else set -- --band "$band"; fi
            "$cli" diagnose "$file" --fs "$fs" --variable "X${n}_DE_time" --bearing 6205 "$@" -o "$out" \
                >"$tmp/o" 2>"$tmp/e" || { bad "CWRU $n --band $band: $(cat "$tmp/e")"; continue; }
            v=$(jget "$out/summary.json" 's["diagnosis"]["verdict"]')
            src=$(jget "$out/summary.json" 's["rpm_source"]')
            [ "$src" = "X${n}RPM" ] || bad "CWRU $n: rpm from $src, expected X${n}RPM"
            if [ "$band" = prewhiten ]; then
                [ "$(jget "$out/summary.json" 's["prewhitened"]')" = True ] || bad "CWRU $n --prewhiten: not recorded"
            fi
            if [ -n "$want" ]; then
                [ "$v" = "$want" ] || bad "CWRU $n --band $band: verdict $v, expected $want ($(cat "$tmp/o"))"
            fi
            echo "CWRU $n --band $band: $(cat "$tmp/o")"
        done
    done
else
    echo "note: $cwru not found, CWRU records skipped"
fi

# ---- rebsim analyze: --band auto finds the 6.3 kHz mode (the paper's case at constant speed), --prewhiten
"$cli" generate --speed constant --rpm 1000 --snr 0 --quiet -o "$tmp/gc" || bad "generate constant"
"$cli" analyze "$tmp/gc" --band auto --quiet -o "$tmp/a1" 2>"$tmp/e" || bad "analyze --band auto: $(cat "$tmp/e")"
python3 - "$tmp/a1/summary.json" <<'PY' || bad "analyze --band auto: band"
import json, sys
b = json.load(open(sys.argv[1]))["band"]
assert b["selection"] == "kurtogram" and b["criterion"] == "envelope", b
assert b["lo_hz"] <= 6300 < b["hi_hz"], ("the band misses the pulse's 6.3 kHz mode", b)
assert b["bw_hz"] >= 1000 and b["lo_limit_hz"] == 500 and abs(b["hi_limit_hz"] - 25000 / 2.56) < 1e-6, b
PY
"$cli" analyze "$tmp/gc" --band auto --criterion kurtosis --levels 5 --min-bw 0 --limits 1000,0 --prewhiten --quiet \
    -o "$tmp/a2" 2>"$tmp/e" || bad "analyze --prewhiten: $(cat "$tmp/e")"
python3 - "$tmp/a2/summary.json" <<'PY' || bad "analyze: the options recorded"
import json, sys
s = json.load(open(sys.argv[1]))
b = s["band"]
assert s["prewhitened"] is True and b["criterion"] == "kurtosis" and b["levels"] == 5, (s["prewhitened"], b)
assert b["min_bw_hz"] == 0 and b["lo_limit_hz"] == 1000 and b["hi_limit_hz"] == 12500 and b["lo_hz"] >= 1000, b
PY
"$cli" analyze "$tmp/gc" --quiet -o "$tmp/a3" || bad "analyze default"
[ "$(jget "$tmp/a3/summary.json" 's["band"]["selection"]')" = fixed ] || bad "analyze: the default band is not fixed"
[ "$(jget "$tmp/a3/summary.json" 's["prewhitened"]')" = False ] || bad "analyze: prewhitened by default"

# ---- bad input: one line naming WORD, exit != 0, no output folder (support/cli_scratch.sh)
w="$g/signal.wav"
refused diagnose "no bearing" "$w" --rpm 1000
refused diagnose "shaft speed" "$w" --bearing 6205
refused diagnose "bearing" "$w" --rpm 1000 --bearing nosuch
refused diagnose "alpha" "$w" --rpm 1000 --bearing 6205 --alpha 2
refused diagnose "slip" "$w" --rpm 1000 --bearing 6205 --slip 0.3
refused diagnose "harmonics" "$w" --rpm 1000 --bearing 6205 --harmonics 0
refused diagnose "sidebands" "$w" --rpm 1000 --bearing 6205 --sidebands 3
refused diagnose "band" "$w" --rpm 1000 --bearing 6205 --band wide
refused diagnose "criterion" "$w" --rpm 1000 --bearing 6205 --criterion peak
refused diagnose "limits" "$w" --rpm 1000 --bearing 6205 --limits 3000,2000
refused diagnose "pitch-diameter" "$w" --rpm 1000 --elements 9 --element-diameter 0.3
refused diagnose "not both" "$w" --rpm 1000 --bearing 6205 --elements 9 --element-diameter 0.3 --pitch-diameter 1.5
refused diagnose "elements" "$w" --rpm 1000 --elements 9.5 --element-diameter 0.3 --pitch-diameter 1.5
refused diagnose "geometry" "$w" --rpm 1000 --elements 9 --element-diameter 2 --pitch-diameter 1.5
refused diagnose "rpm" "$w" --rpm -5 --bearing 6205
refused diagnose "missing.wav" "$tmp/missing.wav" --rpm 1000 --bearing 6205
refused analyze "band" "$w" --band wide
refused analyze "levels" "$w" --band auto --levels 40
refused analyze "band auto: kurtogram: no band at least 20000 Hz wide" "$w" --band auto --min-bw 20000

"$cli" diagnose --help >"$tmp/o" || bad "--help"
for o in rpm tacho markers speed bearing elements band criterion levels min-bw limits prewhiten alpha slip harmonics \
    sidebands format plot quiet; do
    grep -q -- "--$o" "$tmp/o" || bad "diagnose --help lacks --$o"
done
exit $fail
