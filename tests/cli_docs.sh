#!/bin/sh
# The documentation names every option the program knows: for each command, every long option in
# the option tables of cli/cmd_<command>.c is listed by `rebsim <command> --help` and in the
# README's section "### rebsim <command>" (--plot may be described in the figures section instead,
# --output by the README's general note that -o DIR is also --output DIR).
# SPDX-License-Identifier: GPL-3.0-or-later
cli="$1"
name=cli_docs
. "$(dirname "$0")/support/cli_scratch.sh"
SRC=$(cd "$(dirname "$0")/.." && pwd)
readme="$SRC/README.md"
[ -r "$readme" ] || { echo "SKIP: $readme absent"; exit 77; }
grep -q -- '`-o DIR` is also `--output DIR` in every command' "$readme" || bad "README lacks the -o/--output note"
awk '/^### Figures of every command/{on=1;next} /^##/{on=0} on' "$readme" > "$tmp/figures.md"

for cmd in generate analyze pulse bearing paper dataset speed map; do
  awk -v h="### rebsim $cmd" '$0 == h {on=1; next} /^##/ {on=0} on' "$readme" > "$tmp/section.md"
  [ -s "$tmp/section.md" ] || { bad "README has no section '### rebsim $cmd'"; continue; }
  "$cli" "$cmd" --help > "$tmp/help" 2>&1 || bad "rebsim $cmd --help failed"
  tables="$SRC/cli/cmd_$cmd.c"
  # speed and map share the option rows of cli_runup.h
  grep -q CLI_RUNUP_ "$SRC/cli/cmd_$cmd.c" && tables="$tables $SRC/cli/cli_runup.h"
  opts=$(cat $tables | grep -o '{"[a-z0-9-]*", [01]' | sed 's/{"\([^"]*\)".*/\1/' | sort -u)
  [ -n "$opts" ] || bad "no option table found in cli/cmd_$cmd.c"
  for o in $opts; do
    [ "$o" = help ] && continue
    grep -q -- "--$o\b" "$tmp/help" || bad "rebsim $cmd --help does not list --$o"
    grep -q -- "--$o\b" "$tmp/section.md" && continue
    [ "$o" = output ] && continue
    [ "$o" = plot ] && grep -q -- "rebsim $cmd .*--plot" "$tmp/figures.md" && continue
    bad "README section 'rebsim $cmd' does not name --$o"
  done
done
exit $fail
