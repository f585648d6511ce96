#!/bin/sh
# --plot of rebsim generate, analyze and pulse select/inspect: the stated figures exist as valid PNG
# (1200 wide, the stated height, not blank) and SVG files; without --plot no figure is written; a
# run with --plot that fails at the end (a folder blocks the last figure's name, so the output set's
# commit fails) leaves none of the command's files. Self-contained: the hit recording is made from
# the built-in pulse. Python (standard library) decodes the images: tests/support/png_check.py, one
# interpreter for all files.
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
case "$cli" in /*) ;; *) cli="$(pwd)/$cli" ;; esac  # one check runs in another folder
name=cli_plot
. "$(dirname "$0")/support/figure_test.sh"
# figures_in DIR: the figure files (.png, .svg) in DIR, one line
figures_in() { ls -A "$1" 2>/dev/null | grep -E '\.(png|svg)$' | tr '\n' ' '; }
# run_ok NAME CMD...: the command succeeds and prints nothing to stderr
run_ok() {
    name=$1; shift
    "$cli" "$@" >"$tmp/o" 2>"$tmp/e" || { bad "$name: exit $? ($(cat "$tmp/e"))"; return 1; }
    [ -s "$tmp/e" ] && bad "$name: printed to stderr: $(cat "$tmp/e")"
    return 0
}
# blocked NAME DIR BLOCK CMD...: with a folder DIR/BLOCK in the way the run fails with one error
# line and DIR holds nothing but that folder
blocked() {
    name=$1; dir=$2; block=$3; shift 3
    mkdir -p "$dir/$block"
    "$cli" "$@" >"$tmp/o" 2>"$tmp/e" && bad "$name: succeeded although $block is blocked"
    [ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "$name: not one error line: $(cat "$tmp/e")"
    left=$(ls -A "$dir" | tr '\n' ' ')
    [ "$left" = "$block " ] || bad "$name: a failed run left files behind: $left"
}
specs=""

# --- generate: the paper's reference case (built-in SYNTHETIC pulse), 0.5 s to stay fast under ASan
g="$tmp/gen"
run_ok "generate --plot" generate -o "$g" --duration 0.5 --plot
grep -q '"synthetic": true' "$g/meta.json" || bad "generate: meta.json does not mark the pulse synthetic"
for f in plot_signal plot_marker plot_speed plot_frf; do
    for e in png svg; do [ -f "$g/$f.$e" ] || bad "generate --plot: $f.$e missing"; done
done
[ "$(figures_in "$g")" = "plot_frf.png plot_frf.svg plot_marker.png plot_marker.svg plot_signal.png plot_signal.svg plot_speed.png plot_speed.svg " ] \
    || bad "generate --plot: unexpected figure set: $(figures_in "$g")"
specs="$specs $g/plot_signal:900:pixels $g/plot_marker:900 $g/plot_speed:950 $g/plot_frf:950"
run_ok "generate" generate -o "$tmp/gen0" --duration 0.2 --quiet
[ -z "$(figures_in "$tmp/gen0")" ] || bad "generate without --plot wrote figures: $(figures_in "$tmp/gen0")"
blocked "generate --plot (blocked)" "$tmp/genx" plot_frf.svg generate -o "$tmp/genx" --duration 0.2 --plot

# --- analyze the generated folder: pre-generated, shaft and bearing-rate marker sets
a="$tmp/ana"
run_ok "analyze --plot" analyze "$g" -o "$a" --brief --plot
[ "$(figures_in "$a")" = "plot_envelope.png plot_envelope.svg plot_marker_speed.png plot_marker_speed.svg plot_order_spectra.png plot_order_spectra.svg plot_spectrum.png plot_spectrum.svg " ] \
    || bad "analyze --plot: unexpected figure set: $(figures_in "$a")"
specs="$specs $a/plot_spectrum:650 $a/plot_envelope:950 $a/plot_marker_speed:650 $a/plot_order_spectra:1100:pixels"
# a record of many fault periods (3 s, 244 BPFO periods) gets the envelope's zoom panel on 5 of
# them (issue 10 item 9: a 10 s envelope drew as a solid block): three panels, 1300 high
run_ok "generate 3 s" generate -o "$tmp/gen3" --duration 3 --quiet
run_ok "analyze --plot (3 s)" analyze "$tmp/gen3" -o "$tmp/ana3" --brief --plot
specs="$specs $tmp/ana3/plot_envelope:1300:pixels"
run_ok "analyze" analyze "$tmp/gen0" -o "$tmp/ana0" --brief --quiet
[ -z "$(figures_in "$tmp/ana0")" ] || bad "analyze without --plot wrote figures: $(figures_in "$tmp/ana0")"
[ -f "$tmp/ana0/summary.json" ] || bad "analyze: no summary.json"
blocked "analyze --plot (blocked)" "$tmp/anax" plot_order_spectra.svg analyze "$tmp/gen0" -o "$tmp/anax" --brief --plot

# --- pulse: a hit recording made from the built-in pulse (raw float32 at 25 kHz): four hits at
# 0.3, 1.1, 1.9, 2.7 s scaled 0.55, 1.25, 0.8, 1.04 (peak 50 g) on 1 mg noise, clipped at +/- 55 g,
# so hit 2 saturates and hit 4 is chosen
run_ok "pulse builtin" pulse builtin -o "$tmp/b.f32"
python3 - "$tmp/b.f32" "$tmp/rec.f32" <<'PYEOF' || bad "making the hit recording"
import array, random, sys
p = array.array('f'); p.frombytes(open(sys.argv[1], 'rb').read())
fs = 25000; rnd = random.Random(7)
x = [rnd.gauss(0.0, 0.001) for _ in range(int(3.4 * fs))]
for at, sc in ((0.3, 0.55), (1.1, 1.25), (1.9, 0.8), (2.7, 1.04)):
    s0 = int(round(at * fs))
    for i, v in enumerate(p):
        if s0 + i < len(x): x[s0 + i] += sc * v
array.array('f', [max(-55.0, min(55.0, v)) for v in x]).tofile(open(sys.argv[2], 'wb'))
PYEOF
s="$tmp/sel"
mkdir -p "$s"
run_ok "pulse select --plot" pulse select "$tmp/rec.f32" --fs 25000 --full-scale 55 -o "$s/p.wav" --plot
grep -q "chosen: hit 4" "$tmp/o" || bad "pulse select: hit 4 not chosen: $(cat "$tmp/o")"
[ -f "$s/p.wav" ] || bad "pulse select --plot: p.wav missing"
[ "$(figures_in "$s")" = "p_decay.png p_decay.svg p_hits.png p_hits.svg " ] \
    || bad "pulse select --plot: unexpected figure set: $(figures_in "$s")"
specs="$specs $s/p_hits:950:pixels $s/p_decay:600"
mkdir -p "$tmp/sel0"
run_ok "pulse select" pulse select "$tmp/rec.f32" --fs 25000 --full-scale 55 -o "$tmp/sel0/p.wav"
[ "$(ls -A "$tmp/sel0")" = "p.wav" ] || bad "pulse select without --plot: $(ls -A "$tmp/sel0" | tr '\n' ' ')"
blocked "pulse select --plot (blocked)" "$tmp/selx" p_decay.svg \
    pulse select "$tmp/rec.f32" --fs 25000 --full-scale 55 -o "$tmp/selx/p.wav" --plot
"$cli" pulse select "$tmp/rec.f32" --fs 25000 --plot >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] || bad "pulse select --plot without -o: exit code"
grep -q "needs -o" "$tmp/e" || bad "pulse select --plot without -o: message: $(cat "$tmp/e")"

i="$tmp/ins"
run_ok "pulse inspect --plot" pulse inspect "$tmp/b.f32" --fs 25000 --plot "$i"
[ "$(ls -A "$i" | tr '\n' ' ')" = "plot_trimmed_spectra.png plot_trimmed_spectra.svg " ] \
    || bad "pulse inspect --plot: unexpected files: $(ls -A "$i" | tr '\n' ' ')"
specs="$specs $i/plot_trimmed_spectra:1100"
mkdir -p "$tmp/cwd"
(cd "$tmp/cwd" && "$cli" pulse inspect "$tmp/b.f32" --fs 25000 >/dev/null 2>&1) || bad "pulse inspect: exit"
[ -z "$(ls -A "$tmp/cwd")" ] || bad "pulse inspect without --plot wrote files: $(ls -A "$tmp/cwd")"
blocked "pulse inspect --plot (blocked)" "$tmp/insx" plot_trimmed_spectra.svg \
    pulse inspect "$tmp/b.f32" --fs 25000 --plot "$tmp/insx"
"$cli" pulse inspect "$tmp/b.f32" --fs 25000 --lengths 0.5,0.4,0.3,0.2,0.1,0.05,0.02,0.01,0.005 --plot "$tmp/i9" \
    >/dev/null 2>"$tmp/e"
[ $? -eq 2 ] || bad "pulse inspect --plot with 9 lengths: exit code"
[ -e "$tmp/i9" ] && bad "pulse inspect --plot with 9 lengths created its folder"

# --- every figure file: valid PNG of the stated size (some decoded: not blank) and valid SVG
# shellcheck disable=SC2086
python3 "$PNG_CHECK_DIR/png_check.py" $specs || fail=1

[ $fail -eq 0 ] && echo "cli_plot: all checks passed"
exit $fail
