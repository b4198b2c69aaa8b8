#!/usr/bin/env bash
# tests/test_install.sh - make install into temporary prefixes, then build and
# run tests/consumer/ outside the source tree against the installed library:
# pkg-config + shared, pkg-config --static + libdctvol.a, and as C++ (g++).
# Checks the SONAME and links, that the exported symbols are exactly the
# functions and objects the public headers declare (both ways), DESTDIR +
# LIBDIR staging, and that make uninstall removes every installed file.
# Run from the top of the tree: BUILD=build-inst bash tests/test_install.sh
# (or make test-install). Env: BUILD, MAKE, CC, CXX (g++), PKG_CONFIG.
# One line per check, "ok ..." or "FAIL ..."; exit status 1 on any failure.
set -u
BUILD=${BUILD:-build}
MAKE=${MAKE:-make}
CC=${CC:-cc}
CXX=${CXX:-g++}
PKG_CONFIG=${PKG_CONFIG:-pkg-config}
WARN="-std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Wundef -Werror"
CXXWARN="-std=c++11 -Wall -Wextra -pedantic -Werror"

fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }
# check DESCRIPTION COMMAND...: ok when the command succeeds
check() { local what=$1; shift; if "$@"; then ok "$what"; else bad "$what"; fi; }

tmp=$(mktemp -d /tmp/dctvol-inst-XXXXXX) || exit 1
trap 'rm -rf "$tmp"' EXIT
log=$tmp/log

mk() { $MAKE --no-print-directory -s BUILD="$BUILD" CC="$CC" "$@" >>"$log" 2>&1; }

ver() { sed -n "s/^#define DCTVOL_VERSION_$1 \\([0-9][0-9]*\\)\$/\\1/p" include/dctvol.h; }
MAJOR=$(ver MAJOR); MINOR=$(ver MINOR); PATCH=$(ver PATCH)
VERSION=$MAJOR.$MINOR.$PATCH
check "version $VERSION read from include/dctvol.h equals DCTVOL_VERSION_STRING" \
  grep -q "^#define DCTVOL_VERSION_STRING \"$VERSION\"\$" include/dctvol.h

# ---- install into a plain prefix -----------------------------------------
P=$tmp/prefix
if ! mk install PREFIX="$P"; then cat "$log"; bad "make install PREFIX=$P"; exit 1; fi
ok "make install PREFIX=$P"
(cd "$P" && find . \( -type f -o -type l \) | sort) >"$tmp/files"
cat >"$tmp/expect" <<EOT
./include/dctvol.h
./include/dctvol_render.h
./include/dctvol_stdio.h
./include/dctvol_thread.h
./lib/libdctvol.a
./lib/libdctvol.so
./lib/libdctvol.so.$MAJOR
./lib/libdctvol.so.$VERSION
./lib/pkgconfig/dctvol.pc
EOT
check "installed files are the headers, .a, .so + 2 links, dctvol.pc" cmp -s "$tmp/files" "$tmp/expect" \
  || diff "$tmp/expect" "$tmp/files"
SO=$P/lib/libdctvol.so.$VERSION
check "libdctvol.so -> libdctvol.so.$MAJOR -> libdctvol.so.$VERSION" \
  test "$(readlink "$P/lib/libdctvol.so")" = "libdctvol.so.$MAJOR" -a "$(readlink "$P/lib/libdctvol.so.$MAJOR")" = "libdctvol.so.$VERSION"
soname=$(readelf -d "$SO" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
check "SONAME is libdctvol.so.$MAJOR (readelf -d: $soname)" test "$soname" = "libdctvol.so.$MAJOR"
needed=$(readelf -d "$SO" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')
check "shared library needs only libc and libm: $needed" \
  test -z "$(printf '%s\n' $needed | grep -Ev '^(libc|libm)\.so\.[0-9]+$')"
check "installed modes: headers, .a, .pc 644, .so 755" \
  test "$(stat -c %a "$P/include/dctvol.h" "$P/lib/libdctvol.a" "$P/lib/pkgconfig/dctvol.pc" "$SO" | tr '\n' ' ')" = "644 644 644 755 "

# ---- exported symbols == declared in the public headers --------------------
nm -D --defined-only "$SO" | awk '{print $3}' | sort >"$tmp/exported"
# Declared: preprocess the installed headers (comments and macros gone) and
# take every dctvol_ name followed by "(" or "[" (a function or an array
# object) but not after "(*" (function pointer typedefs: "(*dctvol_x_fn)(").
printf '#include <dctvol.h>\n#include <dctvol_render.h>\n#include <dctvol_stdio.h>\n#include <dctvol_thread.h>\n' >"$tmp/all.c"
if $CC -E -P -DDCTVOL_API= -I"$P/include" "$tmp/all.c" >"$tmp/all.i" 2>>"$log"; then
  grep -oE '(\([[:space:]]*\*[[:space:]]*)?\bdctvol_[A-Za-z0-9_]+[[:space:]]*[([]' "$tmp/all.i" \
    | grep -v '^(' | sed -E 's/[[:space:]]*[([]$//' | sort -u >"$tmp/declared"
else
  bad "preprocess the installed headers"; : >"$tmp/declared"
fi
echo "     exported symbols ($(wc -l <"$tmp/exported")): $(tr '\n' ' ' <"$tmp/exported")"
check "every exported symbol starts with dctvol_ (nm -D --defined-only)" \
  test -s "$tmp/exported" -a -z "$(grep -v '^dctvol_' "$tmp/exported")"
check "no internal dctvol__ symbol is exported" test -z "$(grep '^dctvol__' "$tmp/exported")"
missing=$(comm -23 "$tmp/declared" "$tmp/exported" | tr '\n' ' ')
extra=$(comm -13 "$tmp/declared" "$tmp/exported" | tr '\n' ' ')
check "every function/object declared in the headers is exported ($(wc -l <"$tmp/declared") declared)${missing:+: missing $missing}" \
  test -s "$tmp/declared" -a -z "$missing"
check "nothing is exported that the headers do not declare${extra:+: extra $extra}" test -z "$extra"
echo "     shared library size: $(stat -c %s "$SO") bytes ($(size "$SO" | awk 'NR==2{print "text "$1", data "$2", bss "$3}')), static: $(stat -c %s "$P/lib/libdctvol.a") bytes"

# ---- consumer outside the tree -------------------------------------------
C=$tmp/consumer
mkdir -p "$C" && cp tests/consumer/consumer.c tests/consumer/consumer.cpp "$C/"
export PKG_CONFIG_PATH=$P/lib/pkgconfig
unset PKG_CONFIG_SYSROOT_DIR PKG_CONFIG_LIBDIR 2>/dev/null || true
check "pkg-config --modversion dctvol is $VERSION" test "$($PKG_CONFIG --modversion dctvol 2>>"$log")" = "$VERSION"
pcl() { echo $($PKG_CONFIG "$@" dctvol); } # word-split: pkg-config leaves a trailing blank
check "pkg-config --libs dctvol: -L$P/lib -ldctvol" test "$(pcl --libs)" = "-L$P/lib -ldctvol"
check "pkg-config --static --libs dctvol adds Libs.private -lm -lpthread" test "$(pcl --static --libs)" = "-L$P/lib -ldctvol -lm -lpthread"
check "pkg-config --cflags dctvol: -I$P/include" test "$(pcl --cflags)" = "-I$P/include"

# run NAME BINARY [ENV...]: run the consumer, its summary line in the log
run() { local name=$1 bin=$2; shift 2; if (cd "$C" && env "$@" "$bin") >"$C/$name.out" 2>&1; then
  ok "$name consumer runs: $(tail -n 1 "$C/$name.out")"; else cat "$C/$name.out"; bad "$name consumer runs"; fi; }

# shared
if (cd "$C" && $CC $WARN -O2 consumer.c $($PKG_CONFIG --cflags --libs dctvol) -o c-shared) >>"$log" 2>&1; then
  ok "build consumer.c with pkg-config --cflags --libs dctvol ($CC)"
  check "c-shared NEEDS libdctvol.so.$MAJOR" sh -c "readelf -d '$C/c-shared' | grep -q 'NEEDED.*\\[libdctvol.so.$MAJOR\\]'"
  check "c-shared resolves libdctvol to the installed copy (ldd)" \
    sh -c "LD_LIBRARY_PATH='$P/lib' ldd '$C/c-shared' | grep -q 'libdctvol.so.$MAJOR => $P/lib/libdctvol.so.$MAJOR'"
  run shared ./c-shared LD_LIBRARY_PATH="$P/lib"
else cat "$log"; bad "build consumer.c against the shared library"; fi

# static: pkg-config --static and -static: no shared object at all
if (cd "$C" && $CC $WARN -O2 -static consumer.c $($PKG_CONFIG --cflags --static --libs dctvol) -o c-static) >>"$log" 2>&1; then
  ok "build consumer.c -static with pkg-config --static --libs dctvol"
  check "c-static has no libdctvol.so NEEDED (readelf -d)" sh -c "! readelf -d '$C/c-static' 2>/dev/null | grep -q 'NEEDED.*libdctvol'"
  check "c-static defines dctvol_decoder_open itself (nm)" sh -c "nm '$C/c-static' | grep -q ' T dctvol_decoder_open\$'"
  run static ./c-static
else cat "$log"; bad "build consumer.c against libdctvol.a"; fi

# C++
if command -v "$CXX" >/dev/null 2>&1; then
  if (cd "$C" && $CXX $CXXWARN -O2 consumer.cpp $($PKG_CONFIG --cflags --libs dctvol) -o cxx-shared) >>"$log" 2>&1; then
    ok "build consumer.cpp with $CXX $CXXWARN (all four headers)"
    run c++ ./cxx-shared LD_LIBRARY_PATH="$P/lib"
  else cat "$log"; bad "build consumer.cpp with $CXX"; fi
else bad "no C++ compiler $CXX"; fi

# ---- uninstall leaves nothing of ours, and nothing else is removed --------
echo keep >"$P/lib/not-ours.txt"
if mk uninstall PREFIX="$P"; then ok "make uninstall PREFIX=$P"; else bad "make uninstall PREFIX=$P"; fi
left=$(cd "$P" && find . \( -type f -o -type l \) | sort | tr '\n' ' ')
check "after uninstall only the foreign file is left: $left" test "$left" = "./lib/not-ours.txt "

# ---- DESTDIR staging with LIBDIR and INCLUDEDIR of their own ---------------
S=$tmp/stage
vars=(DESTDIR="$S" PREFIX=/opt/dctvol LIBDIR=/opt/dctvol/lib64 INCLUDEDIR=/opt/dctvol/include/dctvol)
if mk install "${vars[@]}"; then ok "make install DESTDIR PREFIX=/opt/dctvol LIBDIR=.../lib64 INCLUDEDIR=.../include/dctvol"
else cat "$log"; bad "make install with DESTDIR"; fi
check "staged: header, .so and .pc under DESTDIR" test -f "$S/opt/dctvol/include/dctvol/dctvol_render.h" \
  -a -L "$S/opt/dctvol/lib64/libdctvol.so.$MAJOR" -a -f "$S/opt/dctvol/lib64/pkgconfig/dctvol.pc"
check "staged dctvol.pc names the final prefix, not DESTDIR" \
  sh -c "grep -qx 'prefix=/opt/dctvol' '$S/opt/dctvol/lib64/pkgconfig/dctvol.pc' && grep -qx 'libdir=\${exec_prefix}/lib64' '$S/opt/dctvol/lib64/pkgconfig/dctvol.pc' && ! grep -q '$S' '$S/opt/dctvol/lib64/pkgconfig/dctvol.pc'"
if (cd "$C" && PKG_CONFIG_PATH="$S/opt/dctvol/lib64/pkgconfig" PKG_CONFIG_SYSROOT_DIR="$S" \
      sh -c "$CC $WARN -O2 consumer.c \$($PKG_CONFIG --cflags --libs dctvol) -o c-staged") >>"$log" 2>&1; then
  ok "build consumer.c against the staged tree (PKG_CONFIG_SYSROOT_DIR)"
  run staged ./c-staged LD_LIBRARY_PATH="$S/opt/dctvol/lib64"
else cat "$log"; bad "build consumer.c against the staged tree"; fi
mk uninstall "${vars[@]}" || bad "make uninstall with DESTDIR"
left=$(cd "$S" && find . \( -type f -o -type l \) | tr '\n' ' ')
check "after uninstall DESTDIR holds no file${left:+: $left}" test -z "$left"

# ---- the installed headers describe the default configuration -------------
if mk -j1 install PREFIX="$tmp/cfg" CFLAGS="-DDCTVOL_NO_FLOAT=1"; then
  bad "make install refuses CFLAGS=-DDCTVOL_NO_FLOAT=1"
else
  check "make install refuses CFLAGS=-DDCTVOL_NO_FLOAT=1 and installs nothing" test ! -e "$tmp/cfg"
fi

if [ $fail -ne 0 ]; then echo "test_install: FAILED"; exit 1; fi
echo "test_install: all checks passed"
