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
refused end_rpm 5 "--end-rpm" generate --speed ramp --end-rpm 1e12 --duration 0.1
refused bandwidth 5 "--bandwidth 1e+12 Hz is above --fs / 2" generate --speed random --bandwidth 1e12
refused rpm 5 "impact rate --order x highest shaft speed .*(--rpm + --fm-amp)" generate --rpm 1e12
refused max_rpm 5 "(--max-rpm)" generate --speed random --max-rpm 1e9
refused fm_rate 5 "--fm-rate 20000 Hz is above --fs / 2" generate --fm-rate 2e4
refused order 5 "above --fs / 2" generate --order 1e6
# a block of 2^61 samples overflowed its allocation (heap corruption, abort)
refused block 5 "--block 2305843009213693952: must be 1 .. 4194304 samples" generate --block 2305843009213693952
refused block0 5 "--block.* 1" generate --block 0
# --- odd messages: a clear range error naming the option and the reason
refused fs_builtin 5 "--fs: built-in pulse: fs 1000 Hz is outside 1600" generate --fs 1000

echo "cli_hostile: $pass passed"
exit $fail
