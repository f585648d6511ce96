# Shared start of the figure tests (cli_paper.sh, cli_plot.sh), sourced after setting `name`:
# the scratch folder $tmp, `fail` and `bad MESSAGE` (support/cli_scratch.sh), LeakSanitizer
# told not to print its suppression statistics (the program suppresses fontconfig's never-freed
# caches, cmd_paper.c; stderr must hold nothing but error lines), PNG_CHECK_DIR for
# png_check.py, and a skip (exit 77) when python3, which decodes the images, is missing (a failure
# with REB_REQUIRE_ORACLES=1, as make test sets).
# SPDX-License-Identifier: GPL-3.0-or-later
PNG_CHECK_DIR="$(cd "$(dirname "$0")" && pwd)/support"
export PNG_CHECK_DIR
. "$(dirname "$0")/support/cli_scratch.sh"
LSAN_OPTIONS="${LSAN_OPTIONS:+$LSAN_OPTIONS:}print_suppressions=0"
export LSAN_OPTIONS
if ! command -v python3 >/dev/null 2>&1; then
    [ "${REB_REQUIRE_ORACLES:-}" = 1 ] && { echo "FAILED: python3 is needed to decode the PNG files (REB_REQUIRE_ORACLES=1)"; exit 1; }
    echo "skipped: python3 is needed to decode the PNG files"
    exit 77
fi
