#!/bin/sh
# Hostile input from the command line (issue 14): huge but finite parameters, odd values, files
# that lie, interrupted runs, two writers, non-UTF-8 paths. Each bad case: exit non-zero, one line
# on stderr naming the option and the reason, nothing written, and quickly.
# usage: sh cli_hostile.sh /path/to/rebsim
# SPDX-License-Identifier: GPL-3.0-or-later
set -u
REB=$1
name=cli_hostile
. "$(dirname "$0")/support/cli_scratch.sh"
pass=0
ok() { pass=$((pass + 1)); }

# refused NAME SECONDS PATTERN -- rebsim arguments... (output folder $tmp/out_NAME, given by the caller as @OUT@)
refused() {
  rname=$1; secs=$2; pat=$3; shift 3
  out="$tmp/out_$rname"
  start=$(date +%s)
  timeout "$secs" "$REB" "$@" -o "$out" > "$tmp/stdout" 2> "$tmp/stderr"
  rc=$?
  if [ $rc -eq 124 ]; then bad "$rname: still running after $secs s"; return; fi
  if [ $rc -eq 0 ]; then bad "$rname: exit 0"; return; fi
  lines=$(wc -l < "$tmp/stderr")
  [ "$lines" -eq 1 ] || { bad "$rname: $lines lines on stderr: $(cat "$tmp/stderr")"; return; }
  grep -q -- "$pat" "$tmp/stderr" || { bad "$rname: message does not match '$pat': $(cat "$tmp/stderr")"; return; }
  grep -qi -- "nan\|inf\b" "$tmp/stderr" && { bad "$rname: message shows a NaN/inf: $(cat "$tmp/stderr")"; return; }
  [ -e "$out" ] && { bad "$rname: $out was created"; return; }
  ok
}

# --- huge but finite parameters: refused up front, naming the option (they ran for minutes)
refused end_rpm 5 "x the highest shaft speed 1e+12 rpm (--start-rpm/--end-rpm) = .* is above --fs / 2" generate --speed ramp --end-rpm 1e12 --duration 0.1
refused bandwidth 5 "--bandwidth 1e+12 Hz is above --fs / 2" generate --speed random --bandwidth 1e12
refused rpm 5 "^rebsim generate: error: --order 4.88 x the highest shaft speed 1e+12 rpm (--rpm + --fm-amp)" generate --rpm 1e12
refused max_rpm 5 "1e+09 rpm (--max-rpm)" generate --speed random --max-rpm 1e9
refused fm_rate 5 "--fm-rate 20000 Hz is above --fs / 2" generate --fm-rate 2e4
refused order 5 "above --fs / 2" generate --order 1e6
# a block of 2^61 samples overflowed its allocation (heap corruption, abort)
refused block 5 "--block 2305843009213693952: must be 1 .. 4194304 samples" generate --block 2305843009213693952
refused block0 5 "--block.* 1" generate --block 0
# --- odd messages: a clear range error naming the option and the reason
refused fs_builtin 5 "--fs: built-in pulse: fs 1000 Hz is outside 1600" generate --fs 1000
# analyze's ranges (the audit found --bands -1,5000 and --tol 1e308 accepted)
"$REB" generate --duration 0.2 -o "$tmp/ga" --quiet || bad "analyze ranges: generate failed"
refused bands_neg 10 "--bands: band 1 (-1..5000 Hz) must satisfy 0 <= low < high <= 12500 Hz" analyze "$tmp/ga" --bands -1,5000
refused tol_huge 10 "--tol: 1e+308 must lie in \[0, 0.5)" analyze "$tmp/ga" --tol 1e308

# --- interrupted runs and two writers (issue 14 items 5 and 7)
# wait_tmp DIR: until a rebsim temporary appears in DIR (at most 10 s)
wait_tmp() {
  k=0
  while [ $k -lt 200 ]; do
    ls -A "$1" 2>/dev/null | grep -q '\.tmp-' && return 0
    sleep 0.05
    k=$((k + 1))
  done
  return 1
}
has_tmp() { ls -A "$1" 2>/dev/null | grep -q '\.tmp-'; }

# SIGINT / SIGTERM during a long generate: it stops at the next block, removes its temporaries,
# says so in one line and ends by the signal (128 + n); nothing is left in the folder
for sn in INT:2 TERM:15; do
  sig=${sn%:*}
  d="$tmp/sig_$sig"
  mkdir -p "$d"
  # a shell starts background jobs with SIGINT ignored, and rebsim keeps an ignored signal ignored:
  # env restores the default, as for a program started from a terminal
  env --default-signal=INT,TERM "$REB" generate --duration 3600 --format f32 -o "$d" > "$tmp/sig.out" 2> "$tmp/sig.err" &
  pid=$!
  if ! wait_tmp "$d"; then bad "SIG$sig: no temporary appeared"; kill -9 $pid; wait $pid; continue; fi
  kill -$sig $pid
  wait $pid
  rc=$?
  want=$((128 + ${sn#*:}))
  [ $rc -eq $want ] && ok || bad "SIG$sig: exit $rc, expected $want (ended by the signal)"
  [ -z "$(ls -A "$d")" ] && ok || bad "SIG$sig: left $(ls -A "$d" | tr '\n' ' ')"
  [ "$(wc -l < "$tmp/sig.err")" -eq 1 ] && grep -q "interrupted by SIG$sig: nothing written" "$tmp/sig.err" && ok \
    || bad "SIG$sig: message: $(cat "$tmp/sig.err")"
done

# SIGINT / SIGTERM during the other writing commands (analyze, paper, speed, map): each polls the
# signal between its stages, maps, figures and files (the analysis pipeline through its cancel
# callback), so it ends by the signal within a few seconds, says so in one line, and leaves its
# folder as it found it: no temporary, no figure scratch file, no output file
"$REB" generate --duration 300 -o "$tmp/long" --quiet || bad "signals: generating the 300 s record failed"
"$REB" generate --speed ramp --start-rpm 600 --end-rpm 3000 --duration 60 -o "$tmp/runup" --quiet \
  || bad "signals: generating the run-up failed"
ms() { echo $(($(date +%s%N) / 1000000)); }
interrupted() { # NAME -- rebsim arguments (the output folder is added)
  iname=$1; shift
  for sn in INT:2 TERM:15; do
    sig=${sn%:*}
    d="$tmp/int_${iname}_$sig"
    mkdir -p "$d"
    env --default-signal=INT,TERM "$REB" "$@" -o "$d" > "$tmp/int.out" 2> "$tmp/int.err" &
    pid=$!
    # well inside the run: paper, speed and map take 2 s or more, so 1 s; analyze (1-2 s for the
    # 300 s record since the worker pool) is signalled 0.2 s after its first temporary appears
    if [ -n "${IWAIT:-}" ]; then wait_tmp "$d" || bad "$iname SIG$sig: no temporary appeared"; sleep 0.2; else sleep 1; fi
    t0=$(ms)
    kill -$sig $pid
    wait $pid
    rc=$?
    took=$(($(ms) - t0))
    want=$((128 + ${sn#*:}))
    [ $rc -eq $want ] && ok || bad "$iname SIG$sig: exit $rc, expected $want (ended by the signal): $(cat "$tmp/int.err")"
    [ $took -le 5000 ] && ok || bad "$iname SIG$sig: took $took ms to stop"
    [ -z "$(ls -A "$d")" ] && ok || bad "$iname SIG$sig: left $(ls -A "$d" | tr '\n' ' ')"
    # one error line (analyze of a long record also prints its progress lines on stderr)
    [ "$(grep -c ': error: ' "$tmp/int.err")" -eq 1 ] && grep -q "^rebsim ${1}: error: interrupted by SIG$sig: nothing written" "$tmp/int.err" \
      && ok || bad "$iname SIG$sig: message: $(cat "$tmp/int.err")"
  done
}
IWAIT=tmp
interrupted analyze analyze "$tmp/long"
interrupted analyze_plot analyze "$tmp/long" --plot
IWAIT=
interrupted paper paper
interrupted speed speed "$tmp/runup" --rpm-range 300,3600 --plot
interrupted map map "$tmp/runup" --plot

# SIGKILL cannot be caught: its temporaries stay, and the next run into the folder removes them
d="$tmp/kill9"
mkdir -p "$d"
"$REB" generate --duration 3600 --format f32 -o "$d" > /dev/null 2>&1 &
pid=$!
wait_tmp "$d" || bad "SIGKILL: no temporary appeared"
kill -9 $pid
wait $pid 2> /dev/null
has_tmp "$d" && ok || bad "SIGKILL: nothing left to clean (test broken)"
"$REB" generate --duration 0.05 -o "$d" --quiet || bad "run after SIGKILL failed"
has_tmp "$d" && bad "temporaries of the killed run are still there: $(ls -A "$d" | tr '\n' ' ')" || ok
[ -s "$d/meta.json" ] && ok || bad "run after SIGKILL wrote no meta.json"

# a SIGKILLed paper leaves its figure scratch file and temporaries (pid-named); the next run removes them
d="$tmp/kill9paper"
mkdir -p "$d"
"$REB" paper -o "$d" > /dev/null 2>&1 &
pid=$!
k=0
while [ $k -lt 200 ] && ! ls -A "$d" 2>/dev/null | grep -q '^\.rebsim-plot\.tmp-'; do sleep 0.05; k=$((k + 1)); done
kill -9 $pid
wait $pid 2> /dev/null
ls -A "$d" | grep -q '^\.rebsim-plot\.tmp-' && ok || bad "paper SIGKILL: no figure scratch file left (test broken)"
"$REB" generate --duration 0.05 -o "$d" --quiet || bad "run after the killed paper failed"
has_tmp "$d" && bad "paper SIGKILL: temporaries still there: $(ls -A "$d" | tr '\n' ' ')" || ok

# two writers into one folder: the second is refused with one line while the first runs
d="$tmp/lock"
mkdir -p "$d"
env --default-signal=INT,TERM "$REB" generate --duration 3600 --format f32 -o "$d" > /dev/null 2>&1 &
pid=$!
wait_tmp "$d" || bad "lock: no temporary appeared"
"$REB" generate --duration 0.05 -o "$d" > "$tmp/lock.out" 2> "$tmp/lock.err"
rc=$?
[ $rc -ne 0 ] && [ "$(wc -l < "$tmp/lock.err")" -eq 1 ] && grep -q "is in use by another rebsim run" "$tmp/lock.err" && ok \
  || bad "second generate into a busy folder: exit $rc: $(cat "$tmp/lock.err")"
[ -e "$d/meta.json" ] && bad "the refused run wrote meta.json" || ok
kill -INT $pid
wait $pid 2> /dev/null

# two datasets of different specs into one folder, started together: one wins, the other is
# refused (it used to exit 0 with its dataset replaced); the folder verifies as the winner's
spec() { printf '{"seed": %s, "chunk_examples": 1, "params": {"duration_s": 0.3}, "classes": [{"fault": "outer", "order": 3.58, "examples": 4}]}\n' "$1" > "$2"; }
spec 11 "$tmp/specA.json"
spec 22 "$tmp/specB.json"
for trial in 1 2 3; do
  d="$tmp/race$trial"
  "$REB" dataset "$tmp/specA.json" -o "$d" --threads 1 --quiet > /dev/null 2> "$tmp/ra.err" &
  pa=$!
  "$REB" dataset "$tmp/specB.json" -o "$d" --threads 1 --quiet > /dev/null 2> "$tmp/rb.err" &
  pb=$!
  wait $pa; ra=$?
  wait $pb; rb=$?
  if [ $ra -eq 0 ] && [ $rb -eq 0 ]; then bad "race $trial: both datasets exited 0 into one folder"; continue; fi
  if [ $ra -ne 0 ] && [ $rb -ne 0 ]; then bad "race $trial: both failed: $(cat "$tmp/ra.err" "$tmp/rb.err")"; continue; fi
  loser=$tmp/ra.err; [ $ra -eq 0 ] && loser=$tmp/rb.err
  [ "$(wc -l < "$loser")" -eq 1 ] && grep -q "different spec\|in use by another rebsim run" "$loser" && ok \
    || bad "race $trial: loser's message: $(cat "$loser")"
  "$REB" dataset --verify "$d" > /dev/null 2>&1 && ok || bad "race $trial: the winner's dataset does not verify"
done
# the shards of one dataset still run together (a shared lock)
d="$tmp/shards"
"$REB" dataset "$tmp/specA.json" -o "$d" --shard 1/2 --threads 1 --quiet > /dev/null 2> "$tmp/s1.err" &
p1=$!
"$REB" dataset "$tmp/specA.json" -o "$d" --shard 2/2 --threads 1 --quiet > /dev/null 2> "$tmp/s2.err" &
p2=$!
wait $p1; r1=$?
wait $p2; r2=$?
[ $r1 -eq 0 ] && [ $r2 -eq 0 ] && ok || bad "two shards together: exit $r1/$r2: $(cat "$tmp/s1.err" "$tmp/s2.err")"
"$REB" dataset "$tmp/specA.json" -o "$d" --resume --quiet > /dev/null 2>&1 # writes the manifest if a race left it
"$REB" dataset --verify "$d" > /dev/null 2>&1 && ok || bad "two shards together: the dataset does not verify"

# SIGINT during a dataset: it stops after the chunk being written, keeps the finished chunks,
# removes its temporaries; --resume completes it and it verifies
printf '{"seed": 5, "chunk_examples": 1, "params": {"duration_s": 4}, "classes": [{"fault": "inner", "order": 5.4, "examples": 40}]}\n' > "$tmp/long.json"
d="$tmp/dsint"
env --default-signal=INT,TERM "$REB" dataset "$tmp/long.json" -o "$d" --threads 1 --quiet > /dev/null 2> "$tmp/dsint.err" &
pid=$!
k=0
while [ $k -lt 400 ] && [ ! -e "$d/data-000000.h5" ]; do sleep 0.05; k=$((k + 1)); done
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 130 ] && ok || bad "dataset SIGINT: exit $rc (expected 130): $(cat "$tmp/dsint.err")"
grep -q "interrupted by SIGINT" "$tmp/dsint.err" && ok || bad "dataset SIGINT: message: $(cat "$tmp/dsint.err")"
has_tmp "$d" && bad "dataset SIGINT left temporaries: $(ls -A "$d" | tr '\n' ' ')" || ok
"$REB" dataset "$tmp/long.json" -o "$d" --resume --quiet > /dev/null 2>&1 && "$REB" dataset --verify "$d" > /dev/null 2>&1 \
  && ok || bad "dataset after SIGINT: --resume and --verify failed"

# --- non-UTF-8 file names (issue 14 item 8): generate refuses them up front, since meta.json records
# paths as JSON text (before, it exited 0 with a meta.json lacking "parameters"); paper draws the
# name with '?' for the bad bytes (before, PLplot failed late: "UTF-8 string is malformed")
"$REB" generate --duration 0.2 -o "$tmp/p8" --quiet || bad "utf8: making a pulse failed"
bad_name="$tmp/$(printf 'pulse\377\376.wav')"
cp "$tmp/p8/signal.wav" "$bad_name"
refused utf8_pulse 10 "--pulse '.*pulse.xff.xfe.wav': not valid UTF-8 (byte" generate --pulse "$bad_name" --duration 0.1
"$REB" paper --pulse "$bad_name" -o "$tmp/paper8" > /dev/null 2> "$tmp/paper8.err" && [ -s "$tmp/paper8/fig04_decay.png" ] \
  && [ -s "$tmp/paper8/report.md" ] && ok || bad "paper with a non-UTF-8 pulse name: $(cat "$tmp/paper8.err")"

"$REB" pulse inspect "$bad_name" --json > "$tmp/pj.out" 2> "$tmp/pj.err"
[ $? -ne 0 ] && [ ! -s "$tmp/pj.out" ] && grep -q -- "--json: the pulse file name is not valid UTF-8" "$tmp/pj.err" && ok \
  || bad "pulse inspect --json with a non-UTF-8 name: $(cat "$tmp/pj.err")"

# --- dataset --verify covers every file: one flipped byte anywhere in spec.json, a chunk, index.h5
# or manifest.csv, a changed label, a missing file: each fails verify (issue 14 item 6; before, a
# flip was found 1/10 in manifest.csv, 0/5 in index.h5, and a changed label passed)
printf '{"seed": 7, "chunk_examples": 2, "params": {"duration_s": 0.1}, "classes": [{"fault": "healthy", "examples": 2, "params": {"snr_db": 10}}, {"fault": "outer", "order": 3.58, "examples": 2}]}\n' > "$tmp/v.json"
V="$tmp/vset"
"$REB" dataset "$tmp/v.json" -o "$V" --threads 1 --quiet || bad "verify: dataset failed"
"$REB" dataset --verify "$V" > /dev/null 2>&1 && ok || bad "verify: the intact dataset fails verify"
flip() { # file offset: xor the byte at offset with 1
  b=$(od -An -tu1 -j "$2" -N1 "$1" | tr -d ' ')
  printf "\\$(printf %03o $((b ^ 1)))" | dd of="$1" bs=1 seek="$2" conv=notrunc 2> /dev/null
}
for f in spec.json data-000000.h5 data-000001.h5 index.h5 manifest.csv; do
  size=$(wc -c < "$V/$f")
  for k in 1 2 3 4 5; do
    rm -rf "$tmp/vflip"
    cp -r "$V" "$tmp/vflip"
    off=$((size * k / 6))
    flip "$tmp/vflip/$f" "$off"
    cmp -s "$V/$f" "$tmp/vflip/$f" && { bad "verify: flip of $f at $off changed nothing (test broken)"; continue; }
    "$REB" dataset --verify "$tmp/vflip" > /dev/null 2> "$tmp/vflip.err" && bad "verify: a flipped byte in $f at $off of $size passed" || ok
  done
done
rm -rf "$tmp/vlab"
cp -r "$V" "$tmp/vlab"
sed -i 's/^2,outer,outer,/2,healthy,healthy,/' "$tmp/vlab/manifest.csv"
cmp -s "$V/manifest.csv" "$tmp/vlab/manifest.csv" && bad "verify: the label edit changed nothing (test broken)"
"$REB" dataset --verify "$tmp/vlab" > /dev/null 2>&1 && bad "verify: a changed label in manifest.csv passed" || ok
for f in index.h5 SHA256SUMS; do
  rm -rf "$tmp/vdel"
  cp -r "$V" "$tmp/vdel"
  rm -f "$tmp/vdel/$f"
  "$REB" dataset --verify "$tmp/vdel" > /dev/null 2>&1 && bad "verify: a dataset without $f passed" || ok
done
( cd "$V" && sha256sum -c --quiet SHA256SUMS ) > /dev/null 2>&1 && ok || bad "verify: SHA256SUMS is not what sha256sum -c reads"

echo "cli_hostile: $pass passed"
exit $fail
