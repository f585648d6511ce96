#!/bin/sh
# rebsim generate from the command line: outputs, reproducibility, formats, and every bad input
# (one-line message naming the problem, non-zero exit, no partial files).
# usage: sh cli_generate.sh /path/to/rebsim
set -u
REB=$1
T=$(mktemp -d "${REB_TMP:-/tmp}/cli_generate.XXXXXX" 2>/dev/null || mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }

# (--help and the README listing every option: tests/cli_docs.sh)

# --- the reference case
"$REB" generate -o "$T/ref" --quiet || bad "default generate failed"
for f in signal.wav marker.wav speed.wav impacts.csv meta.json; do
  [ -s "$T/ref/$f" ] && ok || bad "default: $f missing"
done
n_imp=$(($(wc -l < "$T/ref/impacts.csv") - 1))
[ "$n_imp" -ge 81 ] && [ "$n_imp" -le 83 ] && ok || bad "default: $n_imp impacts, expected 82 +/- 1"
grep -q '"synthetic": true' "$T/ref/meta.json" && ok || bad "meta.json does not label the built-in pulse synthetic"
grep -q '"label": "synthetic built-in stand-in pulse (not a measurement)' "$T/ref/meta.json" && ok \
  || bad "meta.json lacks the built-in pulse's synthetic label"
# no temporaries left behind
[ "$(ls -A "$T/ref" | grep -c '^\.')" -eq 0 ] && ok || bad "temporary files left in the output folder"

# --- reproduction: --from gives the same bytes; same seed same bytes; other seed other jitter
"$REB" generate --from "$T/ref/meta.json" -o "$T/again" --quiet || bad "--from failed"
for f in signal.wav marker.wav speed.wav impacts.csv meta.json; do
  cmp -s "$T/ref/$f" "$T/again/$f" && ok || bad "--from: $f differs"
done
# --plot is recorded: --from reproduces the figures too, byte for byte
"$REB" generate -o "$T/plotref" --duration 0.3 --plot --quiet && "$REB" generate --from "$T/plotref/meta.json" -o "$T/plotagain" --quiet \
  || bad "--plot / --from failed"
for f in "$T"/plotref/*; do
  cmp -s "$f" "$T/plotagain/$(basename "$f")" && ok || bad "--from of a --plot run: $(basename "$f") differs or is missing"
done
"$REB" generate -o "$T/same" --quiet --block 1000 || bad "generate --block failed"
cmp -s "$T/ref/signal.wav" "$T/same/signal.wav" && ok || bad "block size changed the signal"
"$REB" generate -o "$T/seed2" --seed 2 --quiet || bad "generate --seed 2 failed"
cmp -s "$T/ref/impacts.csv" "$T/seed2/impacts.csv" && bad "another seed gave the same impacts" || ok

# --- formats
for fmt in f32 csv mat; do
  "$REB" generate -o "$T/fmt_$fmt" --format $fmt --quiet || bad "--format $fmt failed"
  [ -s "$T/fmt_$fmt/signal.$fmt" ] && ok || bad "--format $fmt: signal.$fmt missing"
done
# f32: 25000 samples of 4 bytes
[ "$(wc -c < "$T/fmt_f32/signal.f32")" -eq 100000 ] && ok || bad "f32 signal is not 25000 floats"
# a generated signal feeds back in as a pulse file (WAV) and as a background
"$REB" generate -o "$T/frompulse" --pulse "$T/ref/signal.wav" --pulse-length 0.2 --quiet \
  && ok || bad "--pulse WAV failed"
grep -q '"synthetic": false' "$T/frompulse/meta.json" && ok || bad "file pulse labelled synthetic"
# every pulse input kind: .mat by variable name (rate from its fs_hz), one-column CSV (--pulse-fs),
# raw f32 (--pulse-fs), time+value text at another rate (resampled to --fs); each cut to 0.2 s
printf 't,v\n' > "$T/pulse48.csv"
awk 'BEGIN { for (i = 0; i < 9600; i++) printf "%.9f,%.9f\n", i / 48000, exp(-i / 480) * sin(i * 0.8) }' >> "$T/pulse48.csv"
for spec in "mat:$T/fmt_mat/signal.mat --pulse-variable signal" "csv:$T/fmt_csv/signal.csv --pulse-fs 25000" \
            "f32:$T/fmt_f32/signal.f32 --pulse-fs 25000" "t48:$T/pulse48.csv"; do
  tag=${spec%%:*}
  # shellcheck disable=SC2086
  "$REB" generate -o "$T/pk_$tag" --pulse ${spec#*:} --pulse-length 0.2 --quiet && \
    grep -q '"samples": 5000' "$T/pk_$tag/meta.json" && ok || bad "pulse input $tag failed or not 5000 samples"
done

# --- speed files
printf 't_s,rpm\n0,900\n0.5,1000\n1.0,1100\n' > "$T/speed.csv"
"$REB" generate -o "$T/spd" --speed-file "$T/speed.csv" --quiet && ok || bad "speed file failed"
printf '0 15\n0.5 16\n0.8 17\n' > "$T/short.txt"
"$REB" generate -o "$T/spd_hold" --speed-file "$T/short.txt" --speed-unit hz --hold-ends --quiet \
  && ok || bad "--hold-ends failed"

# --hold-ends holds the first and last values outside the rows (speed.csv: one value per sample)
printf '0.2 15\n0.5 16\n0.8 17\n' > "$T/mid.txt"
"$REB" generate -o "$T/hold" --speed-file "$T/mid.txt" --speed-unit hz --hold-ends --format csv --quiet \
  || bad "--hold-ends with a file starting at 0.2 s failed"
[ "$(sed -n 2p "$T/hold/speed.csv")" = 15 ] && [ "$(tail -n 1 "$T/hold/speed.csv")" = 17 ] && \
  [ "$(sed -n 5002p "$T/hold/speed.csv")" = 15 ] && ok || bad "--hold-ends: first/last speeds not held"
# monotone interpolation stays within the rows' range (no overshoot); linear hits 16 at 0.5 s
awk -F, 'NR > 1 && ($1 < 15 || $1 > 17) { exit 1 }' "$T/hold/speed.csv" && ok || bad "monotone speed overshoots"
"$REB" generate -o "$T/hold_lin" --speed-file "$T/mid.txt" --speed-unit hz --hold-ends --interp linear --format csv --quiet \
  && [ "$(sed -n 12502p "$T/hold_lin/speed.csv")" = 16 ] && ok || bad "--interp linear: speed at 0.5 s is not 16"

# unit from the header, any case, in the column that names it; the flag wins over the header
mean_hz() { sed -n 's/.*"mean_shaft_hz": \([0-9.e+-]*\).*/\1/p' "$1/meta.json"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'; }
printf 'time,Speed [HZ]\n0,15\n2,15\n' > "$T/u_hz.csv"
printf 'time,speed (RPM)\n0,900\n2,900\n' > "$T/u_rpm.csv"
printf 't_s,tacho_v,shaft [rpm]\n0,3.3,900\n2,0.1,900\n' > "$T/u_col3.csv"
printf '0 900\n2 900\n' > "$T/u_none.txt"
for u in u_hz u_rpm u_col3; do
  "$REB" generate -o "$T/$u" --speed-file "$T/$u.csv" --quiet && near "$(mean_hz "$T/$u")" 15 1e-9 && ok \
    || bad "$u: mean speed $(mean_hz "$T/$u" 2>/dev/null), expected 15 Hz"
done
"$REB" generate -o "$T/u_flag" --speed-file "$T/u_none.txt" --speed-unit rpm --quiet && near "$(mean_hz "$T/u_flag")" 15 1e-9 \
  && ok || bad "--speed-unit rpm on a headerless file"
# zero speed: no impact while the shaft stands (linear rows: 1000 rpm, stopped on [0.3, 0.6], 1000 rpm)
printf 't_s,rpm\n0,1000\n0.3,1000\n0.3001,0\n0.6,0\n0.6001,1000\n1,1000\n' > "$T/stop.csv"
"$REB" generate -o "$T/stop" --speed-file "$T/stop.csv" --interp linear --quiet || bad "stopped-shaft speed file failed"
awk -F, 'NR > 1 && $2 > 0.3002 && $2 < 0.6 { bad = 1; print "impact at " $2 " s while stopped" } END { exit bad }' \
  "$T/stop/impacts.csv" && ok || bad "impacts while the shaft is stopped"
[ "$(awk -F, 'NR > 1 && $2 >= 0.6' "$T/stop/impacts.csv" | wc -l)" -ge 25 ] && ok || bad "no impacts after the restart"

# --- --from with input files: pulse, speed and background recorded with their SHA-256; the same
# files reproduce every byte; a changed file stops the run (one line, nothing written) unless it
# is named again on the command line
cp "$T/ref/signal.wav" "$T/in_pulse.wav"
cp "$T/ref/signal.wav" "$T/in_bg.wav"
cp "$T/speed.csv" "$T/in_speed.csv"
"$REB" generate -o "$T/inref" --pulse "$T/in_pulse.wav" --pulse-length 0.2 --speed-file "$T/in_speed.csv" \
  --background "$T/in_bg.wav" --background-gain 0.1 --quiet || bad "generate with three input files failed"
for k in pulse_file speed_file background_file; do
  grep -A3 "\"$k\": {" "$T/inref/meta.json" | grep -q '"sha256": "[0-9a-f]\{64\}"' && ok || bad "meta.json: no sha256 for $k"
done
"$REB" generate --from "$T/inref/meta.json" -o "$T/inagain" --quiet || bad "--from with input files failed"
for f in signal.wav marker.wav speed.wav impacts.csv meta.json; do
  cmp -s "$T/inref/$f" "$T/inagain/$f" && ok || bad "--from with input files: $f differs"
done
check_changed() { # what option file
  "$REB" generate --from "$T/inref/meta.json" -o "$T/changed" > "$T/stdout" 2> "$T/stderr"
  rc=$?
  [ $rc -ne 0 ] && [ "$(wc -l < "$T/stderr")" -eq 1 ] && grep -q "$1 .*has changed" "$T/stderr" \
    && [ ! -e "$T/changed" ] && ok || bad "changed $1 not detected (rc $rc): $(cat "$T/stderr")"
  "$REB" generate --from "$T/inref/meta.json" "$2" "$3" -o "$T/changed_ok" --quiet && ok \
    || bad "changed $1 named again with $2 was refused"
  rm -rf "$T/changed_ok"
}
printf 't_s,rpm\n0,900\n0.5,1001\n1.0,1100\n' > "$T/in_speed.csv"
check_changed "speed file" --speed-file "$T/in_speed.csv"
cp "$T/speed.csv" "$T/in_speed.csv"
cp "$T/seed2/signal.wav" "$T/in_pulse.wav"
check_changed "pulse file" --pulse "$T/in_pulse.wav"
cp "$T/ref/signal.wav" "$T/in_pulse.wav"
cp "$T/seed2/signal.wav" "$T/in_bg.wav"
check_changed "background file" --background "$T/in_bg.wav"
cp "$T/ref/signal.wav" "$T/in_bg.wav"
"$REB" generate --from "$T/inref/meta.json" -o "$T/inagain2" --quiet && cmp -s "$T/inref/signal.wav" "$T/inagain2/signal.wav" \
  && ok || bad "restored inputs do not reproduce"

# --- bad input: each must fail with one line naming the problem and leave no folder/file
expect_fail() { # name pattern args...
  name=$1; pat=$2; shift 2
  out="$T/bad_$name"
  "$REB" generate -o "$out" "$@" > "$T/stdout" 2> "$T/stderr"
  rc=$?
  if [ $rc -eq 0 ]; then bad "$name: exit 0"; return; fi
  lines=$(wc -l < "$T/stderr")
  [ "$lines" -eq 1 ] || { bad "$name: $lines lines on stderr: $(cat "$T/stderr")"; return; }
  grep -qi -- "$pat" "$T/stderr" || { bad "$name: message does not name '$pat': $(cat "$T/stderr")"; return; }
  if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then bad "$name: partial output left"; return; fi
  ok
}
: > "$T/empty.wav"
head -c 1000 "$T/ref/signal.wav" > "$T/trunc.wav"
head -c 1001 "$T/fmt_f32/signal.f32" > "$T/trunc.f32"
printf 'not audio at all\n' > "$T/garbage.wav"
cp "$T/ref/signal.wav" "$T/unreadable.wav"; chmod 000 "$T/unreadable.wav"
printf 't_s,rpm\n0,900\n0.5,nan\n1,1000\n' > "$T/nan.csv"
printf 't_s,rpm\n0,900\n0.5,-10\n1,1000\n' > "$T/neg.csv"
printf 't_s,rpm\n0,900\n0.5,950\n0.4,1000\n1,1000\n' > "$T/nonincr.csv"
printf 't_s,rpm\n0,900\n' > "$T/one.csv"
expect_fail missing_pulse "nosuch" --pulse "$T/nosuch.wav"
expect_fail empty_pulse "empty" --pulse "$T/empty.wav"
expect_fail trunc_pulse "trunc" --pulse "$T/trunc.wav"
expect_fail trunc_f32_pulse "trunc" --pulse "$T/trunc.f32" --pulse-fs 25000
head -c 4000 "$T/fmt_f32/signal.f32" > "$T/raw.f32"
expect_fail raw_pulse_no_rate "give it with --pulse-fs" --pulse "$T/raw.f32"
expect_fail raw_background_no_rate "give it with --background-fs" --background "$T/raw.f32"
"$REB" generate -o "$T/rawbg" --background "$T/raw.f32" --background-fs 25000 --quiet && ok || bad "--background-fs failed"
expect_fail garbage_pulse "garbage" --pulse "$T/garbage.wav"
if [ "$(id -u)" -ne 0 ]; then expect_fail unreadable_pulse "unreadable" --pulse "$T/unreadable.wav"; fi
# unreadable for root too: a folder where a file is expected
mkdir -p "$T/folder.wav" "$T/folder.csv"
expect_fail folder_pulse "folder.wav.*is a directory" --pulse "$T/folder.wav"
expect_fail folder_speed "folder.csv.*is a directory" --speed-file "$T/folder.csv"
expect_fail nan_speed "nan.csv line 3: speed is nan" --speed-file "$T/nan.csv"
expect_fail negative_speed "neg.csv line 3: speed -10 rpm is negative" --speed-file "$T/neg.csv"
expect_fail nonincreasing_speed "nonincr.csv line 4: time 0.4 s is not after" --speed-file "$T/nonincr.csv"
printf '# comment\nt_s,hz\n0,15\n\n0.5,15\n0.5,16\n1,16\n' > "$T/dup.csv"
expect_fail repeated_time "dup.csv line 6: time 0.5 s is not after" --speed-file "$T/dup.csv"
printf 't_s,hz\n0,15\ninf,15\n' > "$T/inf.csv"
expect_fail infinite_time "inf.csv line 3: time is not finite" --speed-file "$T/inf.csv"
printf 't_s,hz\n0,15\n1,inf\n' > "$T/infspeed.csv"
expect_fail infinite_speed "line 3: speed inf hz is infinite" --speed-file "$T/infspeed.csv"
printf 't_s,speed\n0,15\n1,15\n' > "$T/nounit.csv"
expect_fail unknown_unit "unit unknown" --speed-file "$T/nounit.csv"
expect_fail one_row "at least 2 rows" --speed-file "$T/one.csv"
expect_fail outside_span "span" --speed-file "$T/short.txt" --speed-unit hz
expect_fail order_zero "order" --order 0
expect_fail order_negative "order" --order -4.88
expect_fail fs_zero "fs" --fs 0
expect_fail fs_negative "fs" --fs -25000
expect_fail duration_zero "duration" --duration 0
expect_fail jitter_negative "jitter" --jitter -0.1
expect_fail jitter_one "jitter" --jitter 1
expect_fail not_a_number "fs" --fs abc
expect_fail unknown_option "unknown option" --frobnicate 3
expect_fail bad_format "format" --format ogg
printf '{"parameters": {"order": "x"}}' > "$T/badmeta.json"
expect_fail from_bad_type "parameters.order: must be a number" --from "$T/badmeta.json"
head -c 300 "$T/ref/meta.json" > "$T/cutmeta.json"
expect_fail from_truncated "cutmeta.json: premature end" --from "$T/cutmeta.json"
expect_fail from_missing "nosuch.json: unable to open" --from "$T/nosuch.json"
expect_fail pulse_cut_without_file "need --pulse (the built-in" --pulse-start 0.1
expect_fail pulse_negative_length "region length -1" --pulse "$T/ref/signal.wav" --pulse-length -1
expect_fail pulse_region_past_end "after the end" --pulse "$T/ref/signal.wav" --pulse-start 5
expect_fail fs_outside_builtin "fs 1e+12 Hz is outside 1600" --fs 1e12
expect_fail absurd_order "--order 1e+09 x the highest shaft speed .* above --fs / 2" --order 1e9 --duration 0.01
# a length the format cannot hold is refused before anything is generated (MAT: 2^31 - 1 bytes per
# variable, WAV: 4 GiB), not after hours of work
expect_fail mat_too_long "mat holds at most" --format mat --duration 20000
expect_fail wav_too_long "wav holds at most" --format wav --duration 50000
# an unwritable output folder: a path under a regular file
: > "$T/plainfile"
"$REB" generate -o "$T/plainfile/out" > "$T/stdout" 2> "$T/stderr"
[ $? -ne 0 ] && [ "$(wc -l < "$T/stderr")" -eq 1 ] && ok || bad "unwritable folder accepted or message not one line"
# a failure inside an existing folder leaves it as it was
mkdir -p "$T/keep"; echo x > "$T/keep/mine.txt"
"$REB" generate -o "$T/keep" --pulse "$T/empty.wav" 2>/dev/null
[ "$(ls -A "$T/keep")" = "mine.txt" ] && ok || bad "failed run changed an existing folder"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ]
