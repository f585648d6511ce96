#!/bin/sh
# rebsim kurtogram: the band of a generated signal holds the SYNTHETIC pulse's 6.3 kHz resonance
# (shaft at 100 rpm, so the modes decay between impacts; tests/test_kurtogram.c explains why), CWRU
# 135 (outer race, 48 kHz) gives 16..18 kHz, the result formats and summary.json, --plot figures,
# --stft, --prewhiten; bad input: one error line, exit != 0, no output folder.
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_kurtogram
. "$(dirname "$0")/support/figure_test.sh"
# field FILE KEY: a number of summary.json's "band" object
field() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["band"][sys.argv[2]])' "$1" "$2"; }
inside() { awk -v a="$1" -v x="$2" -v b="$3" 'BEGIN { exit !(a <= x && x < b) }'; }

"$cli" generate --speed constant --rpm 100 --duration 4 --snr 0 --quiet -o "$tmp/gen" || bad "generate"
"$cli" kurtogram "$tmp/gen" --levels 6 --plot -o "$tmp/k" >"$tmp/o" 2>"$tmp/e" || bad "kurtogram exit: $(cat "$tmp/e")"
[ -s "$tmp/e" ] && bad "kurtogram printed to stderr: $(cat "$tmp/e")"
grep -q '^kurtogram: band ' "$tmp/o" || bad "no summary line: $(cat "$tmp/o")"
lo=$(field "$tmp/k/summary.json" lo_hz); hi=$(field "$tmp/k/summary.json" hi_hz)
inside "$lo" 6300 "$hi" || bad "generated: band $lo..$hi Hz misses the pulse's 6.3 kHz resonance"
for f in results.h5 summary.json plot_kurtogram.png plot_kurtogram.svg; do [ -f "$tmp/k/$f" ] || bad "missing $f"; done
python3 "$PNG_CHECK_DIR/png_check.py" "$tmp/k/plot_kurtogram:700" || bad "figure check"
/usr/bin/python3 - "$tmp/k" <<'PY' || bad "results.h5 / summary.json content"
import json, os, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
assert s["levels"] == 6 and s["selection"]["min_bw_hz"] == 1000 and s["selection"]["lo_hz"] == 500, s
assert abs(s["selection"]["hi_hz"] - 25000 / 2.56) < 1e-6, s
try:
    import h5py
except ImportError:
    sys.exit(1 if os.environ.get("REB_REQUIRE_ORACLES") == "1" else 0)
f = h5py.File(d + "/results.h5")
k = f["kurtogram"]
n = 1 + sum(2 ** j + 3 * 2 ** (j - 1) for j in range(1, 6)) + 2 ** 6
assert k["kurtosis"].shape == (n,), k["kurtosis"].shape
b = s["band"]
i = [j for j in range(n) if k["row"][j] == b["row"] and k["band"][j] == b["index"]][0]
# summary.json holds 12 significant digits (JSON_REAL_PRECISION(12)): equal to within their rounding
tol = 5e-12 * abs(b["kurtosis"])
assert abs(k["kurtosis"][i] - b["kurtosis"]) <= tol, (k["kurtosis"][i], b)
best = max(k["kurtosis"][j] for j in range(n) if k["hi_hz"][j] - k["lo_hz"][j] >= 1000 - 1e-9 and k["lo_hz"][j] >= 500
           and k["hi_hz"][j] <= 25000 / 2.56)
assert best == k["kurtosis"][i] and abs(best - b["kurtosis"]) <= tol, (best, b)
PY

# the envelope-spectrum criterion at the paper's speed (1000 rpm: the resonances ring through the
# 12.3 ms between impacts, Antoni's criterion reads them as tones): the band holds 6.3 kHz
"$cli" generate --speed constant --rpm 1000 --duration 2 --snr 0 --quiet -o "$tmp/gp" || bad "generate 1000 rpm"
"$cli" kurtogram "$tmp/gp" --criterion envelope --quiet -o "$tmp/ke" 2>"$tmp/e" || bad "envelope criterion exit: $(cat "$tmp/e")"
lo=$(field "$tmp/ke/summary.json" lo_hz); hi=$(field "$tmp/ke/summary.json" hi_hz)
inside "$lo" 6300 "$hi" || bad "1000 rpm, envelope criterion: band $lo..$hi Hz misses the 6.3 kHz resonance"
grep -q '"criterion": "envelope"' "$tmp/ke/summary.json" || bad "criterion not recorded"
grep -q '"es_max_hz": 500' "$tmp/ke/summary.json" || bad "es_max_hz not recorded"

# CSV and the STFT spectral kurtosis, pre-whitened
"$cli" kurtogram "$tmp/gen/signal.wav" --format csv --stft 64 --prewhiten --quiet -o "$tmp/kc" 2>"$tmp/e" \
    || bad "csv exit: $(cat "$tmp/e")"
head -1 "$tmp/kc/kurtogram.csv" | grep -q '^level,row,band,lo_hz,hi_hz,fc_hz,kurtosis$' || bad "kurtogram.csv header"
head -1 "$tmp/kc/spectral_kurtosis.csv" | grep -q '^f_hz,spectral_kurtosis$' || bad "spectral_kurtosis.csv header"
[ "$(wc -l <"$tmp/kc/spectral_kurtosis.csv")" -eq 34 ] || bad "spectral_kurtosis.csv rows"
grep -q '"prewhitened": true' "$tmp/kc/summary.json" || bad "prewhitened not recorded"

# CWRU 135: outer race at 48 kHz, drive-end channel X135_DE_time
cwru="${REB_DATA_DIR:-../shared/data}/cwru/135.mat"
if [ -f "$cwru" ]; then
    "$cli" kurtogram "$cwru" --fs 48000 --variable X135_DE_time --quiet -o "$tmp/c" || bad "CWRU 135 exit"
    [ "$(field "$tmp/c/summary.json" lo_hz)" = "16000.0" ] && [ "$(field "$tmp/c/summary.json" hi_hz)" = "18000.0" ] \
        || bad "CWRU 135: band $(field "$tmp/c/summary.json" lo_hz)..$(field "$tmp/c/summary.json" hi_hz), expected 16000..18000"
else
    echo "note: $cwru not found, CWRU case skipped"
fi

# bad input: one line naming WORD, exit != 0, no output folder (support/cli_scratch.sh)
expect_error() { word=$1; shift; refused kurtogram "$word" "$@"; }
w="$tmp/gen/signal.wav"
expect_error levels "$w" --levels
expect_error levels "$w" --levels 17
expect_error "at most 9 levels" "$w" --levels 12
expect_error min-bw "$w" --min-bw -5
expect_error "no band" "$w" --limits 3000,3500
expect_error limits "$w" --limits 3000
expect_error limits "$w" --limits 3000,2000
expect_error criterion "$w" --criterion peak
expect_error lp "$w" --lp 0
expect_error missing.wav "$tmp/missing.wav"
expect_error stft "$w" --stft 2
expect_error format "$w" --format xls
"$cli" kurtogram "$tmp/gen/signal.wav" >"$tmp/o" 2>"$tmp/e" && bad "accepted without -o"
"$cli" kurtogram --help >"$tmp/o" || bad "help exit"
for o in levels criterion lp min-bw limits prewhiten stft format plot; do grep -q -- "--$o" "$tmp/o" || bad "help lacks --$o"; done
exit $fail
