#!/bin/sh
# Run the fuzz targets built by `make fuzz`, one after the other, each as one fuzzing process
# (-jobs=1 -workers=1) at nice 10, so that a shared machine keeps its other cores.
#   sh fuzz/run.sh BUILD time SECONDS [TARGET...]          each target for SECONDS (make fuzz-smoke)
#   sh fuzz/run.sh BUILD runs TEXT_RUNS BINARY_RUNS [TARGET...]   executions per target (the campaign)
# Corpora grow in BUILD/corpus/<target> (seeded from BUILD/seeds/<target> and the regression inputs
# tests/fuzz/<target>), findings go to BUILD/artifacts/<target>/, logs to BUILD/logs/<target>/, and
# one line per target (executions, seconds, executions/s, corpus, findings) to BUILD/fuzz-summary.txt.
# Exit status 1 when any target found a crash, leak, hang (-timeout) or oversized allocation.
# SPDX-License-Identifier: GPL-3.0-or-later
set -u
B=$(cd "$1" && pwd)
mode=$2
shift 2
if [ "$mode" = time ]; then secs=$1; shift; else text_runs=$1; bin_runs=$2; shift 2; fi
SRC=$(cd "$(dirname "$0")/.." && pwd)
targets=${*:-"audio raw text speed mat npy spec meta"}
summary="$B/fuzz-summary.txt"
printf '%-6s %-7s %12s %9s %9s %7s %8s %s\n' target kind executions seconds exec/s corpus findings slow > "$summary"
status=0
for t in $targets; do
  exe="$B/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz/run.sh: $exe missing (make fuzz)"; exit 2; }
  kind=$("$B/fuzz_replay" --list 2>/dev/null | awk -v t="$t" '$1 == t { print $2 }')
  [ -n "$kind" ] || kind=$(case $t in text|speed|spec|meta) echo text ;; *) echo binary ;; esac)
  mkdir -p "$B/corpus/$t" "$B/artifacts/$t" "$B/logs/$t"
  rm -f "$B/logs/$t"/fuzz-*.log
  dict=""
  [ -f "$B/seeds/dict/$t.dict" ] && dict="-dict=$B/seeds/dict/$t.dict"
  maxlen=65536
  [ "$kind" = text ] && maxlen=16384
  if [ "$mode" = time ]; then limit="-max_total_time=$secs"
  elif [ "$kind" = text ]; then limit="-runs=$text_runs"
  else limit="-runs=$bin_runs"; fi
  start=$(date +%s)
  : > "$B/logs/$t/.start" # findings of this run are the artifacts newer than this
  # shellcheck disable=SC2086
  (cd "$B/logs/$t" && TMPDIR="$B/logs/$t" nice -n 10 "$exe" -jobs=1 -workers=1 $limit $dict -max_len=$maxlen \
     -timeout=25 -rss_limit_mb=2560 -malloc_limit_mb=2048 -print_final_stats=1 \
     -artifact_prefix="$B/artifacts/$t/" "$B/corpus/$t" "$B/seeds/$t" "$SRC/tests/fuzz/$t" > /dev/null 2>&1)
  end=$(date +%s)
  log=$(ls "$B/logs/$t"/fuzz-*.log 2>/dev/null | head -1)
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" 2>/dev/null | tail -1)
  [ -n "$runs" ] || runs=$(sed -n 's/^Done \([0-9]*\) runs.*/\1/p' "$log" 2>/dev/null | tail -1)
  [ -n "$runs" ] || runs=0
  secs_used=$((end - start))
  rate=$(awk -v r="$runs" -v s="$secs_used" 'BEGIN { printf "%.0f", (s > 0 ? r / s : r) }')
  corpus=$(ls "$B/corpus/$t" | wc -l)
  # crash-, leak-, timeout-, oom- units are findings; slow-unit- ones (over 10 s once, on a loaded
  # machine too) are listed but do not fail the run
  found=$(find "$B/artifacts/$t" -type f -newer "$B/logs/$t/.start" ! -name 'slow-unit-*' | wc -l)
  slow=$(find "$B/artifacts/$t" -type f -newer "$B/logs/$t/.start" -name 'slow-unit-*' | wc -l)
  printf '%-6s %-7s %12s %9s %9s %7s %8s %s\n' "$t" "$kind" "$runs" "$secs_used" "$rate" "$corpus" "$found" "$slow" >> "$summary"
  if [ "$found" -gt 0 ]; then
    status=1
    echo "fuzz $t: $found finding(s) in $B/artifacts/$t (log: $log)"
  fi
done
cat "$summary"
exit $status
