#!/bin/sh
# `cmake --install` into a temporary prefix: headers (no private ones), shared and static library,
# the program and a relocatable rebsim.pc; then every example compiles against the installed tree
# with `pkg-config --cflags --libs [--static] rebsim`, links (shared and static) and runs.
# usage: sh cli_install.sh /path/to/build/rebsim     (the build folder is the program's folder)
# SPDX-License-Identifier: GPL-3.0-or-later
set -u
REB=$1
B=$(cd "$(dirname "$REB")" && pwd)
SRC=$(cd "$(dirname "$0")/.." && pwd)
command -v cmake >/dev/null 2>&1 || { echo "SKIP: cmake not on PATH"; exit 77; }
command -v pkg-config >/dev/null 2>&1 || { echo "SKIP: pkg-config not on PATH"; exit 77; }
CC=${CC:-cc}
command -v "$CC" >/dev/null 2>&1 || { echo "SKIP: no C compiler ($CC)"; exit 77; }
T=$(mktemp -d "${REB_TMP:-/tmp}/cli_install.XXXXXX" 2>/dev/null || mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }

P="$T/prefix"
cmake --install "$B" --prefix "$P" > "$T/install.log" 2>&1 || { cat "$T/install.log"; bad "cmake --install failed"; }

# --- what is installed
for h in "$SRC"/include/rebsim/*.h; do
  [ -f "$P/include/rebsim/$(basename "$h")" ] && ok || bad "header $(basename "$h") not installed"
done
[ -z "$(find "$P" -name '*_internal.h')" ] && ok || bad "private *_internal.h headers installed"
[ -x "$P/bin/rebsim" ] && ok || bad "program not installed"
PC=$(find "$P" -name rebsim.pc | head -n 1)
[ -n "$PC" ] && ok || { bad "rebsim.pc not installed"; echo "$pass passed, $fails failed"; exit 1; }
LIBDIR=$(dirname "$(dirname "$PC")")
[ -f "$LIBDIR/librebsim.a" ] && ok || bad "static library not installed in $LIBDIR"
[ -e "$LIBDIR/librebsim.so" ] && ok || bad "shared library (librebsim.so link) not installed in $LIBDIR"

# the shared library exports the public API only
if command -v nm >/dev/null 2>&1; then
  syms=$(nm -D --defined-only "$LIBDIR/librebsim.so" | awk '$2 == "T" || $2 == "D" || $2 == "B" { print $3 }')
  [ -n "$(printf '%s\n' "$syms" | grep '^reb_[a-z]')" ] && ok || bad "librebsim.so exports no reb_* function"
  priv=$(printf '%s\n' "$syms" | grep -c '^reb__')
  [ "$priv" -eq 0 ] && ok || bad "librebsim.so exports $priv private reb__* symbols"
fi

# --- the installed program runs
"$P/bin/rebsim" --help > "$T/help" 2>&1 && grep -q generate "$T/help" && ok || bad "installed rebsim --help"
"$P/bin/rebsim" generate -o "$T/gen" --quiet && [ -s "$T/gen/signal.wav" ] && ok || bad "installed rebsim generate"

# --- pkg-config finds the installed tree (the prefix is chosen at install time, not configure time)
export PKG_CONFIG_PATH="$(dirname "$PC")${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
cflags=$(pkg-config --cflags rebsim) || bad "pkg-config --cflags rebsim"
libs=$(pkg-config --libs --static rebsim) || bad "pkg-config --libs --static rebsim"
inc=$(pkg-config --variable=includedir rebsim)
[ "$(cd "$inc" 2>/dev/null && pwd)" = "$(cd "$P/include" && pwd)" ] && ok || bad "rebsim.pc includedir '$inc' is not the install prefix"

# every public header compiles on its own (self-contained) as strict C11: one file per header
hdrs=""
for h in "$P"/include/rebsim/*.h; do
  printf '#include <rebsim/%s>\nint main(void) { return 0; }\n' "$(basename "$h")" > "$T/hdr_$(basename "$h" .h).c"
  hdrs="$hdrs $T/hdr_$(basename "$h" .h).c"
done
$CC -std=c11 -Wall -Wextra -Wpedantic -Werror $(pkg-config --cflags rebsim) -fsyntax-only $hdrs 2> "$T/cc.log" \
  && ok || { bad "public headers not self-contained:"; cat "$T/cc.log"; }

# A sanitizer build's libraries need the sanitizer runtime in the example too.
san=""
grep -q '^REB_SANITIZE:BOOL=ON' "$B/CMakeCache.txt" 2>/dev/null && san="-fsanitize=address,undefined"
shlibs=$(pkg-config --libs rebsim) || bad "pkg-config --libs rebsim"
# --static lists the dependencies' private libraries; a Debian -dev package that a dependency's .pc
# names but does not pull in (libmp3lame-dev for sndfile.pc) must be installed for it to link.
missing=""
printf 'int main(void) { return 0; }\n' > "$T/empty.c"
for l in $(pkg-config --libs-only-l --static rebsim); do
  [ "$l" = -lrebsim ] && continue
  $CC -o "$T/empty" "$T/empty.c" $(pkg-config --libs-only-L --static rebsim) "$l" 2>/dev/null || missing="$missing $l"
done
slibs=$(printf ' %s ' "$libs" | sed 's/ -lrebsim / /')
for ex in "$SRC"/examples/*.c; do
  name=$(basename "$ex" .c)
  # shared: -lrebsim resolves to the installed librebsim.so
  if $CC -std=c11 -Wall -Wextra -Wpedantic -Werror $san -o "$T/${name}_shared" "$ex" $cflags $shlibs 2> "$T/cc.log"
  then ok; else cat "$T/cc.log"; bad "$name: does not compile/link against the install"; continue; fi
  LD_LIBRARY_PATH="$LIBDIR" "$T/${name}_shared" "$T/${name}.wav" 10 > "$T/${name}.out" 2>&1 && ok || bad "$name (shared) failed: $(cat "$T/${name}.out")"
  if command -v ldd >/dev/null 2>&1; then
    LD_LIBRARY_PATH="$LIBDIR" ldd "$T/${name}_shared" | grep -q "$LIBDIR/librebsim.so" && ok || bad "$name (shared) does not use the installed librebsim.so"
  fi
  if [ -n "$missing" ]; then
    echo "SKIP: $name static link: system libraries named by dependencies' .pc files are not installed:$missing"
    continue
  fi
  # pkg-config --static as documented (-lrebsim, shared library preferred by the linker) ...
  if $CC -std=c11 $san -o "$T/${name}_pcstatic" "$ex" $cflags $libs 2> "$T/cc.log"
  then ok; else cat "$T/cc.log"; bad "$name: does not link with pkg-config --libs --static rebsim"; fi
  # ... and fully against the static archive, with the private dependencies from --static
  if $CC -std=c11 $san -o "$T/${name}_static" "$ex" $cflags "$LIBDIR/librebsim.a" $slibs 2> "$T/cc.log"
  then ok; else cat "$T/cc.log"; bad "$name: does not link against librebsim.a"; continue; fi
  if command -v ldd >/dev/null 2>&1; then
    ldd "$T/${name}_static" | grep -q librebsim && bad "$name (static) still needs librebsim.so" || ok
  fi
  "$T/${name}_static" "$T/${name}.wav" 10 > "$T/${name}_static.out" 2>&1 && ok || bad "$name (static) failed: $(cat "$T/${name}_static.out")"
  cmp -s "$T/${name}.out" "$T/${name}_static.out" && ok || bad "$name: shared and static outputs differ"
done
# the streaming example wrote 10 s that read back through the installed program's io
grep -q '250000 samples' "$T/stream_to_file.out" 2>/dev/null && [ -s "$T/stream_to_file.wav" ] && ok \
  || bad "stream_to_file: $(cat "$T/stream_to_file.out" 2>/dev/null)"
# the reference example reports the paper's case
grep -q '82 impacts' "$T/reference_case.out" 2>/dev/null && ok || bad "reference_case: not 82 impacts: $(cat "$T/reference_case.out" 2>/dev/null)"
# the analysis example runs the whole chain: 82 pre-generated markers, the order line at BPFO 4.88
grep -q 'pregenerated  82 markers: order line at 4.880' "$T/analyze.out" 2>/dev/null && ok \
  || bad "analyze: $(head -3 "$T/analyze.out" 2>/dev/null)"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ]
