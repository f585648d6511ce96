#!/bin/sh
# rebsim dataset: identical per-example checksums with 1 and 2 threads, 2 MPI ranks and 2 shards;
# a SIGKILLed run resumed equals an uninterrupted run byte for byte; --verify catches a corrupted
# example; the HDF5 output reads with h5dump and python3-h5py; bad specs fail with one line and
# write nothing; --only regenerates an example alone; run to failure labels.
# SPDX-License-Identifier: GPL-3.0-or-later
set -u
R=${1:?usage: cli_dataset.sh /path/to/rebsim}
T=${REB_TMP:-/tmp}/cli_dataset.$$
rm -rf "$T"
mkdir -p "$T"
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }

# Checksums column (example,checksum) of a manifest.
sums() { awk -F, 'NR > 1 { print $1 "," $NF }' "$1"; }

cat > "$T/spec.json" <<'EOF'
{"seed": 2385, "chunk_examples": 2, "bearing": "6205",
 "params": {"duration_s": 0.05, "jitter": {"uniform": [0.01, 0.03]}, "snr_db": {"normal": {"mean": 12, "std": 3, "min": 6, "max": 18}}},
 "classes": [
  {"fault": "healthy", "examples": 3},
  {"fault": "outer", "examples": 4, "params": {"severity": [0.5, 1.25]}},
  {"fault": "inner", "examples": 2, "params": {"speed": "ramp", "end_hz": 25}},
  {"fault": "ball", "examples": 2, "params": {"speed": "random"}}]}
EOF
N=11

# ---- bad specs: one line on stderr, non-zero exit, nothing written
bad() { # name json expected-substring
    printf '%s\n' "$2" > "$T/bad-$1.json"
    "$R" dataset "$T/bad-$1.json" -o "$T/out-bad-$1" --quiet > "$T/bad.out" 2> "$T/bad.err"
    rc=$?
    lines=$(wc -l < "$T/bad.err")
    if [ "$rc" -eq 0 ] || [ "$lines" -ne 1 ] || ! grep -q -- "$3" "$T/bad.err" || [ -e "$T/out-bad-$1" ]; then
        fail "bad spec $1: rc $rc, $lines line(s): $(cat "$T/bad.err")"
    else
        ok "bad spec $1: $(cat "$T/bad.err")"
    fi
}
C='"classes": [{"fault": "outer", "order": 3.58, "examples": 2}]'
bad unknown-key "{\"seed\": 1, \"colour\": 2, $C}" "spec: colour: unknown key"
bad negative-count '{"classes": [{"fault": "outer", "order": 3.58, "examples": -2}]}' "spec: classes\[0\].examples: must be > 0"
bad empty-grid "{\"params\": {\"severity\": []}, $C}" "spec: params.severity: empty list"
bad impossible-dist "{\"params\": {\"jitter\": {\"normal\": {\"mean\": 0.02, \"std\": 0.001, \"min\": 0.5, \"max\": 0.6}}}, $C}" "holds no probability"
bad not-json '{"seed": 1,' "spec: line"
# valid keys, but more than any memory holds: refused before the folder is made
bad huge-example '{"params": {"duration_s": 1e6, "fs_hz": 1e6}, "classes": [{"fault": "outer", "order": 3.58, "examples": 1}]}' "do not fit in memory"
bad huge-count '{"classes": [{"fault": "outer", "order": 3.58, "examples": 100000000000000000}]}' "out of memory"
bad huge-chunk '{"chunk_examples": 100000000000000, "classes": [{"fault": "outer", "order": 3.58, "examples": 10}]}' "out of memory"
bad missing-pulse "{\"pulses\": [{\"file\": \"no-such-pulse.wav\"}], $C}" "pulses\[0\]"

"$R" dataset "$T/spec.json" --check > "$T/check.out" 2>&1 || fail "--check"
grep -q "11 example(s), 6 chunk file(s)" "$T/check.out" || fail "--check output: $(cat "$T/check.out")"

# ---- threads: 1 and 2 give the same bytes
"$R" dataset "$T/spec.json" -o "$T/t1" --threads 1 --quiet > "$T/t1.out" 2> "$T/t1.err" || fail "threads 1 run"
[ -s "$T/t1.out" ] || [ -s "$T/t1.err" ] && fail "--quiet printed: $(cat "$T/t1.out" "$T/t1.err")"
# on a terminal (a pseudo-terminal from script(1)): a bar with examples done, rate and ETA
if command -v script > /dev/null 2>&1; then
    script -qec "'$R' dataset '$T/spec.json' -o '$T/tty' --threads 1" /dev/null > "$T/tty.out" 2>&1 < /dev/null
    if grep -q "\[#*\.*\] 11/11 examples .*/s  ETA 00:00:00" "$T/tty.out"; then ok "progress bar on a terminal"
    else fail "no progress bar on a terminal: $(tr '\r' '\n' < "$T/tty.out" | tail -3)"; fi
fi
"$R" dataset "$T/spec.json" -o "$T/t2" --threads 2 > "$T/t2.out" 2> "$T/t2.err" || fail "threads 2 run"
grep -q "examples" "$T/t2.err" || fail "no progress lines on a non-terminal: $(cat "$T/t2.err")"
[ "$(sums "$T/t1/manifest.csv" | wc -l)" -eq "$N" ] || fail "manifest rows"
if cmp -s "$T/t1/manifest.csv" "$T/t2/manifest.csv"; then ok "1 and 2 threads: same manifest"; else fail "threads differ"; fi
for f in "$T"/t1/data-*.h5; do cmp -s "$f" "$T/t2/$(basename "$f")" || fail "chunk $(basename "$f") differs (threads)"; done

# ---- shards 1/2 then 2/2 into one folder
"$R" dataset "$T/spec.json" -o "$T/sh" --shard 1/2 --quiet || fail "shard 1/2"
[ -e "$T/sh/manifest.csv" ] && fail "manifest written before the last shard"
"$R" dataset "$T/spec.json" -o "$T/sh" --shard 2/2 --quiet || fail "shard 2/2"
if [ "$(sums "$T/sh/manifest.csv")" = "$(sums "$T/t1/manifest.csv")" ]; then ok "shards 1/2 + 2/2: same checksums"; else fail "shards differ"; fi

# ---- MPI: 2 ranks
if "$R" dataset --help | grep -q "MPI support in this build: yes" && command -v mpirun > /dev/null 2>&1; then
    # CI runs as root in a fresh container: allow root, oversubscribe the 2 slots of a small
    # machine, keep to one node (loopback + shared memory: btl self,vader, pml ob1, no UCX/OFI probing
    # of network cards, no CMA single-copy, which containers often forbid), no binding. A runtime
    # that cannot start (no usable interface at all) fails the probe and the case is skipped; every
    # mpirun is bounded by a timeout so a wedged runtime cannot hang the suite.
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 \
        OMPI_MCA_btl=self,vader OMPI_MCA_pml=ob1 OMPI_MCA_mtl=^ofi OMPI_MCA_btl_vader_single_copy_mechanism=none \
        OMPI_MCA_hwloc_base_binding_policy=none OMPI_MCA_plm_rsh_agent=false OMPI_MCA_oob_tcp_if_include=lo
    to=""
    command -v timeout > /dev/null 2>&1 && to="timeout -k 5"
    if ldd "$R" 2> /dev/null | grep -q libasan; then
        # Open MPI's plugins allocate at MPI_Init, never free, and are dlclose'd at MPI_Finalize, so
        # LeakSanitizer sees their leaks as "<unknown module>" that no suppression can name. Leak
        # checking of our own code is covered by the runs above; here ASan still checks memory errors.
        echo "note: ASan build: leak detection off for the mpirun case (Open MPI plugin leaks)"
        asan_mpi="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
    else
        asan_mpi="${ASAN_OPTIONS:-}"
    fi
    if ! ${to:+$to 30} mpirun -np 2 --oversubscribe true > "$T/mpi.out" 2>&1; then
        echo "skip: MPI case: the Open MPI runtime does not start here (or took > 30 s): $(head -3 "$T/mpi.out")"
    elif env ASAN_OPTIONS="$asan_mpi" ${to:+$to 120} mpirun -np 2 --oversubscribe "$R" dataset "$T/spec.json" -o "$T/mpi" --threads 1 --quiet > "$T/mpi.out" 2>&1; then
        if [ "$(sums "$T/mpi/manifest.csv")" = "$(sums "$T/t1/manifest.csv")" ]; then ok "2 MPI ranks: same checksums"
        else fail "MPI checksums differ"; fi
        for f in "$T"/t1/data-*.h5; do cmp -s "$f" "$T/mpi/$(basename "$f")" || fail "chunk $(basename "$f") differs (MPI)"; done
    else
        fail "mpirun -np 2 (exit 124 = timed out after 120 s): $(tail -5 "$T/mpi.out")"
    fi
else
    echo "skip: MPI case (this build has no MPI or mpirun is missing)"
fi

# ---- killed mid-way (SIGKILL after the second chunk file), then --resume
REB_DATASET_TEST_KILL_AFTER=4 "$R" dataset "$T/spec.json" -o "$T/k" --threads 2 --quiet > /dev/null 2>&1
rc=$?
[ "$rc" -eq 137 ] || fail "kill hook: rc $rc, want 137 (SIGKILL)"
[ -e "$T/k/manifest.csv" ] && fail "a killed run left a manifest"
: > "$T/k/.data-000003.h5.tmp-424242-hdf5ds" # what a kill inside an HDF5 write leaves
"$R" dataset "$T/spec.json" -o "$T/k" --quiet > /dev/null 2> "$T/k.err" && fail "rerun without --resume accepted"
grep -q -- "--resume" "$T/k.err" || fail "no --resume hint: $(cat "$T/k.err")"
"$R" dataset "$T/spec.json" -o "$T/k" --resume --quiet || fail "resume"
[ -e "$T/k/.data-000003.h5.tmp-424242-hdf5ds" ] && fail "stale temporary kept"
same=1
for f in "$T"/t1/*; do cmp -s "$f" "$T/k/$(basename "$f")" || { same=0; fail "resumed $(basename "$f") differs"; }; done
[ "$same" -eq 1 ] && ok "SIGKILLed + resumed = uninterrupted, byte for byte"

# ---- external SIGKILL at a random moment of a longer run, then resume
sed -e 's/"chunk_examples": 2/"chunk_examples": 3/' -e 's/"examples": 4/"examples": 20/' "$T/spec.json" > "$T/long.json"
"$R" dataset "$T/long.json" -o "$T/lref" --quiet || fail "long reference"
"$R" dataset "$T/long.json" -o "$T/lk" --threads 1 --quiet &
pid=$!
i=0
while [ ! -e "$T/lk/data-000001.h5" ] && [ $i -lt 200 ]; do sleep 0.01; i=$((i + 1)); done
kill -9 $pid 2> /dev/null
wait $pid 2> /dev/null
[ -e "$T/lk/manifest.csv" ] && fail "the long run finished before the kill: the resume case tested nothing"
"$R" dataset "$T/long.json" -o "$T/lk" --resume --quiet || fail "resume after external kill"
same=1
for f in "$T"/lref/*; do cmp -s "$f" "$T/lk/$(basename "$f")" || { same=0; fail "externally killed: $(basename "$f") differs"; }; done
[ "$same" -eq 1 ] && ok "externally SIGKILLed + resumed = uninterrupted"

# ---- verify: OK, then a changed sample and a damaged byte are caught
"$R" dataset --verify "$T/t1" > "$T/v.out" 2>&1 || fail "verify of a good dataset: $(cat "$T/v.out")"
grep -q "11/11 examples.*OK" "$T/v.out" || fail "verify output: $(cat "$T/v.out")"
PY=/usr/bin/python3
if [ -x "$PY" ] && "$PY" -c "import h5py" 2> /dev/null; then
    cp -r "$T/t1" "$T/c1"
    "$PY" -c "
import h5py
with h5py.File('$T/c1/data-000002.h5', 'r+') as f:
    f['signals'][1, 100] += 0.001
" || fail "h5py edit"
    if "$R" dataset --verify "$T/c1" > "$T/v.out" 2>&1; then fail "verify missed a changed sample"
    else grep -q "example 5" "$T/v.out" && ok "verify names the corrupted example 5" || fail "verify message: $(cat "$T/v.out")"; fi
    # The documented Python reading recipe (docs/dataset.md).
    "$PY" - "$T/t1" > "$T/py.out" 2>&1 <<'EOF' || fail "python3-h5py read: $(cat "$T/py.out")"
import glob, sys, h5py, numpy as np
out = sys.argv[1]
X, y, sums = [], [], []
for fn in sorted(glob.glob(out + "/data-*.h5")):
    with h5py.File(fn, "r") as f:
        X.append(f["signals"][:])
        ex = f["examples"][:]
        y += [c.decode() for c in ex["class"]]
        sums += list(ex["checksum"])
        imp = f["impacts"][:]
        assert (imp["example"] >= ex["example"][0]).all()
X = np.concatenate(X)
def fnv(a):
    h = 0xcbf29ce484222325
    for b in a.astype("<f4").tobytes():
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h
assert X.shape == (11, 1250), X.shape
assert all(fnv(X[i]) == int(sums[i]) for i in range(len(X)))
print(X.shape, y[0], y[-1])
EOF
    grep -q "(11, 1250) healthy ball" "$T/py.out" && ok "python3-h5py reads the layout, checksums agree"
    # The documented recipe, literally (extracted from docs/dataset.md), on a folder named out.
    DOC="$(dirname "$0")/../docs/dataset.md"
    if [ -f "$DOC" ]; then
        awk '/^With Python/ { f = 1 } f && /^```python/ { g = 1; next } g && /^```/ { exit } g' "$DOC" > "$T/doc-recipe.py"
        printf '%s\n' 'assert X.shape == (11, 1250) and len(y) == 11 and y[0] == "healthy", (X.shape, y)' \
            'f = h5py.File("out/index.h5")' 'assert (f["signals"][:] == X).all()' 'print("recipe ok")' >> "$T/doc-recipe.py"
        mkdir -p "$T/docpy" && ln -s "$T/t1" "$T/docpy/out"
        (cd "$T/docpy" && "$PY" "$T/doc-recipe.py") > "$T/py.out" 2>&1 && grep -q "recipe ok" "$T/py.out" &&
            ok "the documented python3-h5py recipe runs as written" || fail "documented recipe: $(tail -5 "$T/py.out")"
    fi
    # index.h5: virtual datasets over the chunk files, opened from another folder.
    (cd / && "$PY" -c "
import glob, h5py, numpy as np
f = h5py.File('$T/t1/index.h5', 'r')
X = np.concatenate([h5py.File(g, 'r')['signals'][:] for g in sorted(glob.glob('$T/t1/data-*.h5'))])
assert (f['signals'][:] == X).all() and list(f['examples']['example']) == list(range(11))
assert len(f['impacts']) == sum(int(n) for n in f['examples']['n_impacts'])
") > "$T/py.out" 2>&1 && ok "index.h5 joins the chunk files" || fail "index.h5: $(cat "$T/py.out")"
else
    if [ "${REB_REQUIRE_ORACLES:-}" = 1 ]; then
        fail "/usr/bin/python3 without h5py, and REB_REQUIRE_ORACLES=1 (make test installs it)"
    else
        echo "skip: python3-h5py cases (/usr/bin/python3 without h5py)"
    fi
fi
cp -r "$T/t1" "$T/c2"
f="$T/c2/data-000003.h5"
sz=$(wc -c < "$f")
printf '\377\377\377\377\377\377\377\377' | dd of="$f" bs=1 seek=$((sz / 2)) conv=notrunc 2> /dev/null
"$R" dataset --verify "$T/c2" > "$T/v.out" 2>&1 && fail "verify missed a damaged byte"
rm "$T/c2/data-000004.h5"
"$R" dataset --verify "$T/c2" > "$T/v.out" 2>&1 && fail "verify missed a missing chunk"
# A manifest whose checksum of example 2 was changed.
cp -r "$T/t1" "$T/c3"
awk -F, 'BEGIN { OFS = "," } NR == 4 { $NF = "0123456789abcdef" } { print }' "$T/t1/manifest.csv" > "$T/c3/manifest.csv"
"$R" dataset --verify "$T/c3" > "$T/v.out" 2>&1 && fail "verify missed a manifest mismatch"
grep -q "example 2: its manifest.csv line differs" "$T/v.out" || fail "manifest mismatch message: $(cat "$T/v.out")"

# ---- h5dump
if command -v h5dump > /dev/null 2>&1; then
    h5dump -H "$T/t1/data-000000.h5" > "$T/h5.out" 2>&1 || fail "h5dump -H"
    grep -q 'DATASET "signals"' "$T/h5.out" && grep -q 'DATASET "examples"' "$T/h5.out" &&
        grep -q 'DATASET "impacts"' "$T/h5.out" || fail "h5dump layout"
    h5dump -d /examples -A 0 "$T/t1/data-000001.h5" | grep -q '"outer"' || fail "h5dump examples table"
    ok "h5dump reads the chunk files"
    # The documented commands, literally (extracted from docs/dataset.md), on a folder named out.
    DOC="$(dirname "$0")/../docs/dataset.md"
    if [ -f "$DOC" ]; then
        awk '/^With `h5dump`/ { f = 1 } f && /^```sh/ { g = 1; next } g && /^```/ { exit } g' "$DOC" > "$T/doc-h5dump.sh"
        [ "$(grep -c '^h5dump ' "$T/doc-h5dump.sh")" -ge 4 ] || fail "docs: h5dump recipe not found"
        mkdir -p "$T/doc" && ln -s "$T/t1" "$T/doc/out"
        if (cd "$T/doc" && set -e && . "$T/doc-h5dump.sh") > "$T/doc-h5dump.out" 2>&1 &&
            grep -q 'COUNT ( 1, 10 )' "$T/doc-h5dump.out" && grep -q '"seed":2385' "$T/doc-h5dump.out" &&
            grep -q '"healthy"' "$T/doc-h5dump.out"; then
            ok "the documented h5dump commands run as written"
        else
            fail "documented h5dump commands: $(tail -5 "$T/doc-h5dump.out")"
        fi
        h5dump -d /signals -s "10,0" -c "1,3" "$T/t1/index.h5" | grep -q '(10,0):' || fail "h5dump of index.h5"
    fi
else
    echo "skip: h5dump (hdf5-tools not installed)"
fi

# ---- --only: regenerated alone, same checksum as in the manifest
"$R" dataset "$T/spec.json" --only 5 -o "$T/ex5.h5" > "$T/only.out" || fail "--only"
want=$(awk -F, 'NR == 7 { print $NF }' "$T/t1/manifest.csv")
got=$(awk -F, 'NR == 2 { print $NF }' "$T/only.out")
[ -n "$want" ] && [ "$want" = "$got" ] && ok "--only 5 checksum $got" || fail "--only 5: $got, manifest $want"
[ -s "$T/ex5.h5" ] || fail "--only -o wrote nothing"
if command -v h5dump > /dev/null 2>&1; then
    h5dump -a /first_example "$T/ex5.h5" | grep -q "(0): 5" || fail "--only -o: first_example is not 5"
fi
"$R" dataset "$T/spec.json" --only 11 > /dev/null 2>&1 && fail "--only beyond the count accepted"

# ---- one WAV per example
"$R" dataset "$T/spec.json" -o "$T/w" --wav --quiet || fail "--wav run"
[ "$(ls "$T/w/wav" | wc -l)" -eq "$N" ] || fail "--wav: $(ls "$T/w/wav" | wc -l) files"
ls -a "$T/w/wav" | grep -q tmp && fail "--wav left a temporary"
# what a kill while writing a WAV leaves: --resume removes it and rewrites the WAVs
: > "$T/w/wav/.example-00000003.wav.tmp-4194303-Ab12xY"
"$R" dataset "$T/spec.json" -o "$T/w" --wav --resume --quiet || fail "--wav --resume"
[ -e "$T/w/wav/.example-00000003.wav.tmp-4194303-Ab12xY" ] && fail "--wav --resume kept a stale WAV temporary"
[ "$(ls "$T/w/wav" | wc -l)" -eq "$N" ] || fail "--wav --resume: $(ls "$T/w/wav" | wc -l) files"
# read back from the chunk file (after the run) = regenerated alone (--only): the same WAV bytes
"$R" dataset "$T/spec.json" --only 5 -o "$T/only5.wav" > /dev/null || fail "--only -o .wav"
cmp -s "$T/only5.wav" "$T/w/wav/example-00000005.wav" && ok "--wav example 5 = --only 5 -o .wav" ||
    fail "--wav example 5 differs from the regenerated one"
# a rate a WAV cannot store: refused before anything is written
sed 's/"duration_s": 0.05,/"duration_s": 0.05, "fs_hz": 25000.5,/' "$T/spec.json" > "$T/frac.json"
"$R" dataset "$T/frac.json" -o "$T/wfrac" --wav --quiet > /dev/null 2> "$T/wf.err" && fail "--wav with fs 25000.5 accepted"
[ "$(wc -l < "$T/wf.err")" -eq 1 ] && grep -q "integer sampling rate" "$T/wf.err" || fail "--wav rate message: $(cat "$T/wf.err")"
[ -e "$T/wfrac" ] && fail "--wav with a bad rate wrote $T/wfrac"

# ---- run to failure
cat > "$T/rtf.json" <<'EOF'
{"seed": 3, "run_to_failure": {"duration_s": 3, "window_s": 0.25, "block_s": 0.1, "law": "linear",
 "onset_s": 0.5, "severity_start": 0.1, "severity_end": 1.1, "fault": "outer", "bearing": "6205",
 "params": {"snr_db": 20, "speed": "constant", "shaft_hz": 29.95}}}
EOF
"$R" dataset "$T/rtf.json" -o "$T/rtf" --quiet || fail "run to failure"
[ "$(wc -l < "$T/rtf/windows.csv")" -eq 13 ] || fail "windows.csv rows"
# Severity: 0 before the onset, linear after: window 11 (centre 2.875 s) = 0.1 + (2.375 / 2.5).
awk -F, 'NR == 2 && $4 != 0 { exit 1 } NR == 13 { d = $4 - (0.1 + 2.375 / 2.5); if (d > 1e-12 || d < -1e-12) exit 1; if ($5 != 0) exit 1 }' \
    "$T/rtf/windows.csv" || fail "windows severity/rul: $(sed -n '2p;13p' "$T/rtf/windows.csv")"
if command -v h5dump > /dev/null 2>&1; then
    h5dump -H "$T/rtf/run.h5" | grep -q "( 75000 )" || fail "run.h5 signal length"
fi
# not resumable, not split: refused with one line, nothing written (docs/dataset.md, --help)
for o in --resume "--shard 1/2" --wav; do
    # shellcheck disable=SC2086
    "$R" dataset "$T/rtf.json" -o "$T/rtf-no" $o --quiet > /dev/null 2> "$T/rtf.err" && fail "run to failure with $o accepted"
    [ "$(wc -l < "$T/rtf.err")" -eq 1 ] && grep -q "not resumable" "$T/rtf.err" || fail "rtf $o message: $(cat "$T/rtf.err")"
    [ -e "$T/rtf-no" ] && fail "run to failure with $o wrote $T/rtf-no"
done
"$R" dataset --help | grep -q "NOT resumable" || fail "--help does not say that a run to failure is not resumable"
# killed mid-way: no run.h5 appears (only a temporary)
sed 's/"duration_s": 3,/"duration_s": 600,/' "$T/rtf.json" > "$T/rtf-long.json"
"$R" dataset "$T/rtf-long.json" -o "$T/rtfk" --quiet &
pid=$!
i=0
while ! ls -a "$T/rtfk" 2> /dev/null | grep -q '^\.run\.h5\.tmp-' && [ $i -lt 300 ]; do sleep 0.01; i=$((i + 1)); done
kill -9 $pid 2> /dev/null
wait $pid 2> /dev/null
[ -e "$T/rtfk/run.h5" ] || [ -e "$T/rtfk/windows.csv" ] && fail "a killed run to failure left run.h5 or windows.csv"

if [ "$fails" -ne 0 ]; then
    echo "$fails failure(s)"
    exit 1
fi
echo "all dataset CLI checks passed"
exit 0
