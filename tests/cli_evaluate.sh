#!/bin/sh
# rebsim evaluate: on a small grid (SNR -20..0 dB, 20 faulty and 20 healthy examples per point, the
# paper's case at constant speed) Pd rises with SNR within the Monte-Carlo error (and by more than
# it from -20 to 0 dB), the pooled Pfa at the threshold is below 0.05, the kurtogram band is never
# worse than the fixed band beyond the error; the chunk files and tables are the same bytes with 1
# and 2 threads and after a SIGKILL + --resume; the outputs (CSV, results, summary.json, figures);
# bad specs: one error line naming the key, exit != 0, nothing written.
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_evaluate
. "$(dirname "$0")/support/figure_test.sh"

cat >"$tmp/grid.json" <<'EOF'
{
  "seed": 7,
  "repetitions": 20,
  "params": {"duration_s": 1, "fs_hz": 25000, "speed": "constant", "shaft_hz": 16.6667, "order": 4.88, "jitter": 0.02},
  "grid": {"snr_db": [-20, -10, -4, -2, 0]},
  "pipelines": [{"name": "fixed"}, {"name": "kurtogram", "band": "auto"}]
}
EOF
"$cli" evaluate "$tmp/grid.json" -o "$tmp/g" --threads 2 >"$tmp/o" 2>"$tmp/e" || bad "grid run: $(cat "$tmp/e")"
grep -q '^evaluated 200 examples' "$tmp/o" || bad "summary line: $(cat "$tmp/o")"
for f in spec.json pd_pfa.csv results.h5 summary.json evaluate_pd.png evaluate_pd.svg evaluate_roc.png; do
    [ -f "$tmp/g/$f" ] || bad "missing $f"
done
python3 "$PNG_CHECK_DIR/png_check.py" "$tmp/g/evaluate_pd:960" "$tmp/g/evaluate_roc:800" || bad "figure check"
python3 - "$tmp/g" <<'PY' || bad "detection numbers"
import json, math, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
assert s["threshold"] == 2 and s["repetitions"] == 20 and s["grid_points"] == 5, s["threshold"]
snr = [g["parameters"]["snr_db"] for g in s["grid"]]
assert snr == [-20, -10, -4, -2, 0], snr
N = 20
def z(a, b):  # two-proportion z of a - b, pooled rate
    p = (a + b) / 2
    return 0 if p in (0, 1) else (a - b) / math.sqrt(p * (1 - p) * 2 / N)
pd = {}
for p in s["pipelines"]:
    n = p["name"]
    pd[n] = [g["pipelines"][n]["pd"] for g in s["grid"]]
    ck = p["checks"]
    assert ck["axis"] == "snr_db" and ck["monotone"], (n, ck)
    # the library's check, recomputed: no fall of more than z = 2 from one SNR to the next
    assert all(z(pd[n][i], pd[n][i + 1]) <= 2 for i in range(4)), (n, pd[n])
    assert z(pd[n][-1], pd[n][0]) > 2, ("Pd does not rise from -20 to 0 dB beyond the error", n, pd[n])
    pooled = p["pooled"]
    assert pooled["n_healthy"] == 100 and pooled["pfa"] < 0.05, (n, pooled)
k = s["pipelines"][1]
assert k["reference"] == "fixed" and k["checks"]["not_worse"], k["checks"]
assert all(z(a, b) <= 2 for a, b in zip(pd["fixed"], pd["kurtogram"])), pd
assert s["pipelines"][0]["reference"] is None
print("Pd fixed", pd["fixed"], "kurtogram", pd["kurtogram"])
PY
head -1 "$tmp/g/pd_pfa.csv" | grep -q '^grid,pipeline,snr_db,n_fault,detected,pd,' || bad "pd_pfa.csv header: $(head -1 "$tmp/g/pd_pfa.csv")"
[ "$(wc -l <"$tmp/g/pd_pfa.csv")" -eq 11 ] || bad "pd_pfa.csv rows"

# 1 and 2 threads, and a SIGKILLed run resumed: the same bytes (a small spec, chunks of 4)
cat >"$tmp/small.json" <<'EOF'
{
  "seed": 3, "repetitions": 4, "chunk_examples": 4,
  "params": {"duration_s": 0.5, "fs_hz": 20000, "speed": "sine", "shaft_hz": 20, "fm_amp_hz": 4, "fm_rate_hz": 2,
             "order": 4.88},
  "grid": {"snr_db": [-6, 0]},
  "pipelines": [{"name": "fixed"}, {"name": "auto_pw", "band": "auto", "prewhiten": true},
                {"name": "orders", "order_tracking": true}]
}
EOF
"$cli" evaluate "$tmp/small.json" -o "$tmp/t1" --threads 1 --quiet --no-plot || bad "1 thread"
"$cli" evaluate "$tmp/small.json" -o "$tmp/t2" --threads 2 --quiet --no-plot || bad "2 threads"
for f in "$tmp"/t1/*; do cmp -s "$f" "$tmp/t2/$(basename "$f")" || bad "1 vs 2 threads: $(basename "$f") differs"; done
[ "$(ls "$tmp/t1" | grep -c '^eval-.*\.csv$')" -eq 4 ] || bad "chunk files: $(ls "$tmp/t1")"
REB_EVAL_TEST_KILL_AFTER=8 "$cli" evaluate "$tmp/small.json" -o "$tmp/k" --threads 2 --quiet --no-plot >/dev/null 2>&1
rc=$?
[ "$rc" -eq 137 ] || bad "kill hook: rc $rc, want 137 (SIGKILL)"
[ -e "$tmp/k/summary.json" ] && bad "a killed run wrote summary.json"
"$cli" evaluate "$tmp/small.json" -o "$tmp/k" --quiet --no-plot 2>"$tmp/e" && bad "rerun without --resume accepted"
grep -q -- "--resume" "$tmp/e" || bad "no --resume hint: $(cat "$tmp/e")"
"$cli" evaluate "$tmp/small.json" -o "$tmp/k" --resume --quiet --no-plot || bad "resume"
for f in "$tmp"/t1/*; do cmp -s "$f" "$tmp/k/$(basename "$f")" || bad "resumed: $(basename "$f") differs"; done
# SIGINT: it stops after the chunk being written (exit 130, one line), keeps the finished chunk
# files and leaves no temporary; --resume completes it with the same bytes
# (env restores the default SIGINT a shell's background job starts with ignored)
sed 's/"repetitions": 4/"repetitions": 12/' "$tmp/small.json" >"$tmp/longer.json" # 12 chunk files
"$cli" evaluate "$tmp/longer.json" -o "$tmp/l2" --threads 2 --quiet --no-plot || bad "longer spec"
env --default-signal=INT "$cli" evaluate "$tmp/longer.json" -o "$tmp/i" --threads 1 --quiet --no-plot >/dev/null 2>"$tmp/e" &
pid=$!
k=0
while [ $k -lt 400 ] && [ ! -e "$tmp/i/eval-000000.csv" ]; do sleep 0.05; k=$((k + 1)); done
kill -INT $pid
wait $pid
rc=$?
[ "$rc" -eq 130 ] || bad "SIGINT: exit $rc, want 130 ($(cat "$tmp/e"))"
grep -q "interrupted by SIGINT" "$tmp/e" || bad "SIGINT: message: $(cat "$tmp/e")"
[ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "SIGINT: not one line: $(cat "$tmp/e")"
ls -A "$tmp/i" | grep -q '\.tmp-' && bad "SIGINT left temporaries: $(ls -A "$tmp/i" | tr '\n' ' ')"
[ -e "$tmp/i/summary.json" ] && bad "an interrupted run wrote summary.json"
"$cli" evaluate "$tmp/longer.json" -o "$tmp/i" --resume --quiet --no-plot || bad "resume after SIGINT"
for f in "$tmp"/l2/*; do cmp -s "$f" "$tmp/i/$(basename "$f")" || bad "after SIGINT + resume: $(basename "$f") differs"; done
# another spec into the same folder is refused
sed 's/"seed": 3/"seed": 4/' "$tmp/small.json" >"$tmp/other.json"
"$cli" evaluate "$tmp/other.json" -o "$tmp/k" --resume --quiet --no-plot 2>"$tmp/e" && bad "another spec accepted"
grep -q "spec.json" "$tmp/e" || bad "another spec: message $(cat "$tmp/e")"
"$cli" evaluate "$tmp/small.json" --check >"$tmp/o" || bad "--check"
grep -q '4 repetitions x 2 grid points x 2 (faulty, healthy) = 16 examples, 3 pipeline' "$tmp/o" || bad "--check: $(cat "$tmp/o")"
"$cli" evaluate "$tmp/small.json" -o "$tmp/csv" --format csv --quiet --no-plot || bad "--format csv"
for f in detection_fixed detection_auto_pw detection_orders roc_fixed roc_auto_pw roc_orders; do
    [ -f "$tmp/csv/$f.csv" ] || bad "--format csv: no $f.csv ($(ls "$tmp/csv"))"
done
head -1 "$tmp/csv/roc_orders.csv" | grep -q '^pfa,pd,threshold$' || bad "roc csv header: $(head -1 "$tmp/csv/roc_orders.csv")"

# bad input: one line naming WORD, exit != 0, no output folder (support/cli_scratch.sh)
expect_error() { printf '%s\n' "$2" >"$tmp/bad.json"; refused evaluate "$1" "$tmp/bad.json" --quiet; }
P='"pipelines": [{"name": "fixed"}]'
O='"params": {"order": 4.88}'
expect_error repetitions "{\"grid\": {\"snr_db\": [0]}, $O, $P}"
expect_error "params.order" "{\"repetitions\": 2, \"grid\": {\"snr_db\": [0]}, $P}"
expect_error "grid.snr_db" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [-500]}, $P}"
expect_error "grid.speed_kind" "{\"repetitions\": 2, $O, \"grid\": {\"speed_kind\": [1]}, $P}"
expect_error "snr_db" "{\"repetitions\": 2, $O, \"grid\": {\"jitter\": [0.01]}, $P}"
expect_error "pipelines" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [0]}}"
expect_error "pipelines\[0\].band" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [0]}, \"pipelines\": [{\"name\": \"a\", \"band\": \"wide\"}]}"
expect_error "pipelines\[1\].name" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [0]}, \"pipelines\": [{\"name\": \"a\"}, {\"name\": \"a\"}]}"
expect_error "reference" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [0]}, \"pipelines\": [{\"name\": \"a\", \"reference\": \"b\"}]}"
expect_error "roc" "{\"repetitions\": 2, $O, \"grid\": {\"snr_db\": [0]}, \"roc\": {\"snr_db\": 5}, $P}"
expect_error "line" "{\"repetitions\": 2,"
"$cli" evaluate "$tmp/missing.json" -o "$tmp/bad" 2>"$tmp/e" && bad "missing spec accepted"
grep -q "missing.json" "$tmp/e" || bad "missing spec: $(cat "$tmp/e")"
"$cli" evaluate "$tmp/small.json" -o "$tmp/bad" --threads 0 2>"$tmp/e" && bad "--threads 0 accepted"
grep -q -- "--threads" "$tmp/e" || bad "--threads 0: $(cat "$tmp/e")"
[ -e "$tmp/bad" ] && bad "a refused run left its folder"

# the example spec (docs/diagnose.md, section 5) stays valid: 7 x 2 grid points x 20 x 2 examples
"$cli" evaluate "$(dirname "$0")/../examples/evaluate_outer.json" --check >"$tmp/o" 2>"$tmp/e" || bad "example spec: $(cat "$tmp/e")"
grep -q '20 repetitions x 14 grid points x 2 (faulty, healthy) = 560 examples, 5 pipeline' "$tmp/o" || bad "example spec: $(cat "$tmp/o")"

"$cli" evaluate --help >"$tmp/o" || bad "--help"
for o in output threads resume format no-plot quiet check; do grep -q -- "--$o" "$tmp/o" || bad "help lacks --$o"; done
exit $fail
