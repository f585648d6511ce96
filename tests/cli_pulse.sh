#!/bin/sh
# rebsim pulse: built-in pulse, select/inspect on the real pyFRF hits, and bad input (one line, exit != 0,
# no partial output file).
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_pulse
. "$(dirname "$0")/support/cli_scratch.sh"
in_range() { awk -v v="$1" -v lo="$2" -v hi="$3" 'BEGIN { exit !(v != "" && v + 0 >= lo && v + 0 <= hi) }'; }

expect_error() { # expect_error WORDS-IN-MESSAGE args...
    want="$1"
    shift
    if "$cli" pulse "$@" >"$tmp/o" 2>"$tmp/e"; then bad "accepted: $*"; return; fi
    [ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "not one line for: $* ($(cat "$tmp/e"))"
    grep -q '^rebsim pulse: error: ' "$tmp/e" || bad "no prefix for: $* ($(cat "$tmp/e"))"
    grep -q -- "$want" "$tmp/e" || bad "message lacks '$want' for: $* ($(cat "$tmp/e"))"
}

# --- built-in pulse: labelled synthetic, resonances in 1.7-2 kHz and 5-8 kHz, decay 0.4-0.6 s
"$cli" pulse builtin -o "$tmp/b.wav" >"$tmp/o" 2>"$tmp/e" || bad "builtin exit ($(cat "$tmp/e"))"
grep -q "synthetic built-in stand-in pulse (not a measurement)" "$tmp/o" || bad "builtin label"
decay=$(sed -n 's/.*decay time \([0-9.]*\) s.*/\1/p' "$tmp/o")
in_range "$decay" 0.4 0.6 || bad "builtin decay '$decay'"
"$cli" pulse inspect "$tmp/b.wav" --lengths 0.5 --peaks 2 >"$tmp/o" 2>"$tmp/e" || bad "inspect builtin ($(cat "$tmp/e"))"
f1=$(awk '/freq_hz/ { getline; print $1; exit }' "$tmp/o")
f2=$(awk '/freq_hz/ { getline; getline; print $1; exit }' "$tmp/o")
{ in_range "$f1" 1700 2000 && in_range "$f2" 5000 8000; } || { in_range "$f2" 1700 2000 && in_range "$f1" 5000 8000; } \
    || bad "builtin resonances $f1 $f2"

# --exp-window in inspect: the window lowers the (slowly decaying) peaks; bad values refused
"$cli" pulse inspect "$tmp/b.wav" --lengths 0.5 --peaks 1 --json >"$tmp/o1" 2>"$tmp/e" || bad "inspect json ($(cat "$tmp/e"))"
"$cli" pulse inspect "$tmp/b.wav" --lengths 0.5 --peaks 1 --exp-window 0.01 --json >"$tmp/o2" 2>"$tmp/e" \
    || bad "inspect --exp-window ($(cat "$tmp/e"))"
a1=$(sed -n 's/.*"amplitude": \([0-9.eE+-]*\).*/\1/p' "$tmp/o1")
a2=$(sed -n 's/.*"amplitude": \([0-9.eE+-]*\).*/\1/p' "$tmp/o2")
grep -q '"exp_window": 0.01,' "$tmp/o2" || bad "inspect --exp-window not reported"
awk -v a="$a1" -v b="$a2" 'BEGIN { exit !(a > 0 && b > 0 && b < 0.8 * a) }' || bad "exp window did not lower the peak: $a1 -> $a2"
expect_error "exp-window" inspect "$tmp/b.wav" --exp-window 0
expect_error "exp-window" inspect "$tmp/b.wav" --exp-window 1.5

"$cli" pulse --help >"$tmp/o" || bad "help exit"
for o in fs channel variable full-scale adc-bits threshold-db refractory pre-trigger length keep-dc exp-window \
         force output json lengths peaks half-width floor-db; do
    grep -q -- "--$o" "$tmp/o" || bad "help lacks --$o"
done

# --- bad input without the data
head -c 102400 /dev/zero >"$tmp/zero.f32"
expect_error "no hit" select "$tmp/zero.f32" --fs 25600 -o "$tmp/never.wav"
[ -e "$tmp/never.wav" ] && bad "output left after failure"
expect_error "cannot read" select "$tmp/missing.f32" --fs 25600
expect_error "fs" select "$tmp/zero.f32"
expect_error "not both" select "$tmp/zero.f32" --fs 25600 --full-scale 1 --adc-bits 16
expect_error "exp-window" select "$tmp/zero.f32" --fs 25600 --exp-window 0
expect_error "adc-bits" select "$tmp/zero.f32" --fs 25600 --adc-bits 1
expect_error "length" select "$tmp/zero.f32" --fs 25600 --length -1
expect_error "shorter than the requested length" inspect "$tmp/b.wav" --lengths 0.5,0.8
expect_error "lengths" inspect "$tmp/b.wav" --lengths 0.5,-1
expect_error "unknown subcommand" frobnicate
expect_error "missing subcommand"
expect_error "unknown option" select "$tmp/zero.f32" --fs 25600 --frobnicate
expect_error "fs" builtin --fs 100

# --- real hits (pyFRF): five 1 s records back to back
data="${REB_DATA_DIR:-}/impact-pyfrf"
if [ ! -f "$data/impact1_resp.f32" ]; then
    echo "skipped: real-hit checks (no $data)"
    exit $fail
fi
for k in 1 2 3 4 5; do cat "$data/impact${k}_resp.f32"; done >"$tmp/rec.f32"
for k in 1 2 3 4 5; do cat "$data/impact${k}_force.f32"; done >"$tmp/force.f32"

# peaks 437, 548, 502, 538, 496: with a 520 range hits 2 and 4 are saturated, hit 3 is chosen
"$cli" pulse select "$tmp/rec.f32" --fs 25600 --full-scale 520 -o "$tmp/p.wav" >"$tmp/o" 2>"$tmp/e" \
    || bad "select exit ($(cat "$tmp/e"))"
rows=$(awk '$1 ~ /^[0-9]+$/ && NF >= 8' "$tmp/o")
[ "$(echo "$rows" | wc -l)" -eq 5 ] || bad "select: not 5 hits: $rows"
sat=$(echo "$rows" | awk '$5 == "yes" { printf "%s ", $1 }')
[ "$sat" = "2 4 " ] || bad "saturated hits '$sat'"
chosen=$(echo "$rows" | awk '$NF == "*" { print $1 }')
[ "$chosen" = "3" ] || bad "chosen '$chosen'"
# onsets: the response rises ~22 samples (0.86 ms) into each record; within 1 ms
echo "$rows" | awk '{ d = $2 - ($1 - 1) - 22 / 25600; if (d < 0) d = -d; if (d > 0.001) exit 1 }' \
    || bad "onsets: $rows"
[ -s "$tmp/p.wav" ] || bad "no pulse written"
# the chosen pulse feeds the generator
"$cli" generate --pulse "$tmp/p.wav" --fs 25600 -o "$tmp/gen" >"$tmp/o" 2>"$tmp/e" || bad "generate --pulse ($(cat "$tmp/e"))"
[ -s "$tmp/gen/signal.wav" ] || bad "generate wrote no signal from the chosen pulse"

"$cli" pulse inspect "$tmp/p.wav" --lengths 0.5,0.05 >"$tmp/o" 2>"$tmp/e" || bad "inspect exit ($(cat "$tmp/e"))"
for want in 900 2640 3670 4130 4390 5970; do
    for L in 0.5 0.05; do
        awk -v L="$L" -v w="$want" '
            /^length / { on = ($2 == L) } on && $1 ~ /^[0-9.]+$/ && NF >= 2 { d = $1 - w; if (d < 0) d = -d; if (d <= 0.02 * w) ok = 1 }
            END { exit !ok }' "$tmp/o" || bad "inspect: no resonance near $want Hz at $L s"
    done
done

"$cli" pulse select "$tmp/rec.f32" --fs 25600 --full-scale 520 --json >"$tmp/o" || bad "json exit"
if command -v python3 >/dev/null 2>&1; then
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["chosen"] == 3 and len(d["hits"]) == 5' \
        "$tmp/o" || bad "select json"
    "$cli" pulse inspect "$tmp/p.wav" --json >"$tmp/o" || bad "inspect json exit"
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert len(d["lengths"]) == 4' "$tmp/o" \
        || bad "inspect json"
fi

# a recording that starts 0.1 s into the first hit's ringing: that partial hit is not reported
tail -c +10241 "$tmp/rec.f32" >"$tmp/mid.f32"
"$cli" pulse select "$tmp/mid.f32" --fs 25600 --full-scale 520 >"$tmp/o" 2>"$tmp/e" || bad "mid-ring exit ($(cat "$tmp/e"))"
rows=$(awk '$1 ~ /^[0-9]+$/ && NF >= 8' "$tmp/o")
[ "$(echo "$rows" | wc -l)" -eq 4 ] || bad "mid-ring start: not 4 hits: $rows"
echo "$rows" | awk '{ d = $2 - ($1 - 0.1) - 22 / 25600; if (d < 0) d = -d; if (d > 0.001) exit 1 }' || bad "mid-ring onsets: $rows"
grep -q "^note: the recording starts inside a hit" "$tmp/o" || bad "mid-ring start not noted"

# clipped without a known range: hits 2 and 4 driven 1.3x over a +/-600 ADC (single clipped samples)
if command -v python3 >/dev/null 2>&1; then
    python3 -c '
import struct, sys
out = []
for k in range(1, 6):
    b = open("%s/impact%d_resp.f32" % (sys.argv[1], k), "rb").read()
    g = 1.3 if k in (2, 4) else 1.0
    out += [min(max(g * v, -600.0), 600.0) for v in struct.unpack("<%df" % (len(b) // 4), b)]
open(sys.argv[2], "wb").write(struct.pack("<%df" % len(out), *out))
' "$data" "$tmp/clip.f32" || bad "building the clipped recording"
    "$cli" pulse select "$tmp/clip.f32" --fs 25600 --json >"$tmp/o" 2>"$tmp/e" || bad "clip exit ($(cat "$tmp/e"))"
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))
assert [h["saturated"] for h in d["hits"]] == [False, True, False, True, False], d["hits"]
assert d["chosen"] == 3 and d["rail_hi_count"] >= 2 and d["rail_hi"] == 600.0, d' "$tmp/o" || bad "clipping rails (no range)"

    # --adc-bits 16 on a 16-bit PCM WAV (read normalised) and on the same integer codes as .f32:
    # record 2 scaled so that exactly one sample clips at the positive rail 32767 (a single sample,
    # which no pile-up can show): only the ADC range flags it; hit 4 (98 %) is chosen.
    python3 -c '
import struct, sys, wave
rec = []
for k in range(1, 6):
    b = open("%s/impact%d_resp.f32" % (sys.argv[1], k), "rb").read()
    rec.append(struct.unpack("<%df" % (len(b) // 4), b))
g = 32767.5 / max(rec[1])
codes = [max(-32768, min(32767, int(round(v * g)))) for r in rec for v in r]
assert codes.count(32767) == 1
w = wave.open(sys.argv[2], "wb"); w.setnchannels(1); w.setsampwidth(2); w.setframerate(25600)
w.writeframes(struct.pack("<%dh" % len(codes), *codes)); w.close()
open(sys.argv[3], "wb").write(struct.pack("<%df" % len(codes), *codes))
' "$data" "$tmp/c16.wav" "$tmp/c16.f32" || bad "building the 16-bit recording"
    for f in c16.wav c16.f32; do
        "$cli" pulse select "$tmp/$f" --fs 25600 --adc-bits 16 --json >"$tmp/o" 2>"$tmp/e" || bad "adc-bits $f ($(cat "$tmp/e"))"
        python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))
assert [h["saturated"] for h in d["hits"]] == [False, True, False, False, False], d["hits"]
assert d["chosen"] == 4 and abs(d["hits"][3]["fraction"] - 32125 / 32767) < 1e-4, d' "$tmp/o" || bad "--adc-bits 16 on $f"
    done
fi

# H1 with the force channel: 5 hits averaged, pulse of 0.5 s
"$cli" pulse select "$tmp/rec.f32" --fs 25600 --length 0.5 --force "$tmp/force.f32" -o "$tmp/h.f32" >"$tmp/o" \
    2>"$tmp/e" || bad "h1 exit ($(cat "$tmp/e"))"
grep -q "averaged over 5 hits" "$tmp/o" || bad "h1 hits"
[ "$(wc -c <"$tmp/h.f32")" -eq 51200 ] || bad "h1 length"

# bad input on real data: every hit clipped, recording shorter than the requested length
expect_error "every hit" select "$tmp/rec.f32" --fs 25600 --full-scale 400 -o "$tmp/never.wav"
expect_error "shorter than the requested" select "$tmp/rec.f32" --fs 25600 --length 5 -o "$tmp/never.wav"
expect_error "next hit" select "$tmp/rec.f32" --fs 25600 --full-scale 520 --length 1.5 -o "$tmp/never.wav"
[ -e "$tmp/never.wav" ] && bad "output left after failure"
head -c 1000 "$tmp/force.f32" >"$tmp/short.f32"
expect_error "force" select "$tmp/rec.f32" --fs 25600 --force "$tmp/short.f32"

# issue 10 items 1 and 8: a multi-row .npy (time, force, response) read without --channel is
# refused naming --channel (channel 0, the force, was taken silently); the force row's "hit" (its
# impulse lies before the first onset the detector can see) is cut with a warning on stderr and in
# --json; the response (--channel 1) is not warned about; library messages name the options
npy="$data/measurements_2.npy"
if [ -f "$npy" ]; then
    expect_error "measurements_2.npy holds 2 channels: choose one with --channel N" select "$npy"
    expect_error "measurements_2.npy holds 2 channels: choose one with --channel N" inspect "$npy"
    "$cli" pulse select "$npy" --channel 0 --json >"$tmp/o" 2>"$tmp/e" || bad "--channel 0 ($(cat "$tmp/e"))"
    grep -q "^rebsim pulse: warning: the chosen hit 1 uses 11.7 % of the range" "$tmp/e" || bad "force row: no warning ($(cat "$tmp/e"))"
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert len(d["warnings"]) == 1 and "11.7 %" in d["warnings"][0]' \
        "$tmp/o" || bad "force row: no warning in --json"
    "$cli" pulse select "$npy" --channel 1 >"$tmp/o" 2>"$tmp/e" || bad "--channel 1 ($(cat "$tmp/e"))"
    [ -s "$tmp/e" ] && bad "the response row warned about: $(cat "$tmp/e")"
fi
expect_error ": --length: the recording holds" select "$tmp/rec.f32" --fs 25600 --length 5
expect_error ": --lengths: the pulse is" inspect "$tmp/p.wav" --lengths 0.5,9
expect_error "give it with --fs" select "$tmp/rec.f32"
exit $fail
