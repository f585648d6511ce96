# Shared start of the command-line tests, sourced after setting `name` (the test's name): the
# scratch folder $tmp (under REB_TMP, removed on exit), the flag `fail` and `bad MESSAGE`.
# SPDX-License-Identifier: GPL-3.0-or-later
tmp="${REB_TMP:-/tmp}/$name.$$"
mkdir -p "$tmp" || exit 1
trap 'rm -rf "$tmp"' EXIT
fail=0
bad() { echo "FAIL: $*"; fail=1; }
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
