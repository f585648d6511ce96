# Shared start of the command-line tests, sourced after setting `name` (the test's name): the
# scratch folder $tmp (under REB_TMP, removed on exit), the flag `fail`, `bad MESSAGE` and
# `oracle_missing WHAT`.
# SPDX-License-Identifier: GPL-3.0-or-later
tmp="${REB_TMP:-/tmp}/$name.$$"
mkdir -p "$tmp" || exit 1
trap 'rm -rf "$tmp"' EXIT
fail=0
bad() { echo "FAIL: $*"; fail=1; }
# oracle_missing WHAT: an oracle (python3 or one of its modules) is missing, so the checks that use
# it are not made: said on stdout, and a failure with REB_REQUIRE_ORACLES=1 (make test sets it: its
# scripts/install-deps.sh has installed them, so a missing one is a broken set-up, not a skip).
oracle_missing() {
    if [ "${REB_REQUIRE_ORACLES:-}" = 1 ]; then bad "$* missing (REB_REQUIRE_ORACLES=1: make test installs it)"
    else echo "note: $* missing: the checks that need it are not made"; fi
}
# refused COMMAND WORD ARGS...: `$cli COMMAND ARGS... -o $tmp/bad` fails with exactly one line
# "rebsim COMMAND: error: ..." on stderr naming WORD, and leaves no $tmp/bad.
refused() {
    rcmd=$1; rword=$2; shift 2
    if "$cli" "$rcmd" "$@" -o "$tmp/bad" >"$tmp/refused.o" 2>"$tmp/refused.e"; then bad "accepted: $*"; return; fi
    [ "$(wc -l <"$tmp/refused.e")" -eq 1 ] || bad "not one line for: $* ($(cat "$tmp/refused.e"))"
    grep -q "^rebsim $rcmd: error: " "$tmp/refused.e" || bad "no prefix for: $* ($(cat "$tmp/refused.e"))"
    grep -q -- "$rword" "$tmp/refused.e" || bad "message for $* does not name $rword: $(cat "$tmp/refused.e")"
    [ -e "$tmp/bad" ] && bad "a failed run left $tmp/bad"
    rm -rf "$tmp/bad"
}
# fails_cleanly LABEL ARGS...: `$cli ARGS -o $tmp/x` fails with one error line on stderr (printed)
# and writes nothing; the line is left in $tmp/e
fails_cleanly() {
    label=$1; shift
    rm -rf "$tmp/x"
    "$cli" "$@" -o "$tmp/x" >"$tmp/o" 2>"$tmp/e" && bad "$label: succeeded"
    [ "$(wc -l <"$tmp/e")" -eq 1 ] || bad "$label: not one error line: $(cat "$tmp/e")"
    [ -e "$tmp/x" ] && bad "$label: wrote $tmp/x"
    head -1 "$tmp/e"
}
