#!/bin/bash
# readme_examples.sh - the C examples of README.md's "Using the library",
# compiled and run (issue 6, item 6), so that they cannot rot.
#
# Every ```c block preceded by a line <!-- readme-example: NAME --> is cut
# out of README.md and compiled as it is, against the build tree
# (-Iinclude $BIN/libdctvol.a -lm), with the project's warnings and -Werror,
# by $CC (gcc), by clang if present and by g++ as C++ (the headers promise extern
# "C" use). Each binary runs on a .dcv made by $BIN/dctvol-phantom and its
# output is checked:
#   decode  the dims and macro-block count it prints equal the phantom's
#           (count max(1, ceil((L-3)/29)) per axis, computed here), and the
#           [min, max] of the voxels it decoded equals the index entry's
#           range, which the encoder recorded from its own reconstruction;
#   render  writes a binary PPM: header and size exact, some pixels not
#           black, the "pixels covered" it prints non-zero, and the images of
#           every compiler byte-identical (fixed-point path).
# A marker without a check here, a marker not followed by a ```c fence, or no
# marker at all fails the script, so renaming one cannot disable it silently.
#
# Environment: BIN (default build) the build directory with libdctvol.a and
# the tools; WARN the C warning flags (mk/readme.mk passes the Makefile's);
# CC (default gcc), CLANG (default clang), CXX (default g++); an empty CLANG
# or CXX, or one not installed, is left out with a note. SAN: the sanitizer
# flags the library was built with (make test passes them); with SAN set only
# CC and CXX are used (a gcc-instrumented library needs gcc's runtime).
set -u
SAN=${SAN:-}
if [ -n "$SAN" ]; then CLANG=; fi
BIN=${BIN:-build}
CC=${CC:-gcc}
CLANG=${CLANG-clang}
CXX=${CXX-g++}
WARN=${WARN:--std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Wundef}
CXXWARN="-std=c++11 -Wall -Wextra -Wpedantic -Wshadow -Wcast-qual -Wundef"
README=${README:-README.md}
DIMS=70x61x50

fail() { echo "readme-examples: FAIL: $*"; exit 1; }

[ -f "$README" ] || fail "no $README (run from the top of the tree)"
[ -f "$BIN/libdctvol.a" ] || fail "no $BIN/libdctvol.a (make BUILD=$BIN lib)"
[ -x "$BIN/dctvol-phantom" ] || fail "no $BIN/dctvol-phantom (make BUILD=$BIN tools)"

out=$BIN/readme-examples
rm -rf "$out"
mkdir -p "$out" || fail "cannot create $out"

# Cut the marked blocks out: NAME.c each, names listed in $out/names.
awk -v dir="$out" '
    /^<!-- readme-example: [a-z0-9_-]+ -->$/ {
        name = $3; want_fence = 1; next
    }
    want_fence {
        if ($0 != "```c") { print "marker " name " is not followed by a ```c fence" > "/dev/stderr"; bad = 1 }
        want_fence = 0; inblock = ($0 == "```c"); if (inblock) { print name > (dir "/names"); n++ }
        next
    }
    inblock && $0 == "```" { inblock = 0; close(dir "/" name ".c"); next }
    inblock { print > (dir "/" name ".c") }
    END { if (inblock) { print "block " name " is not closed" > "/dev/stderr"; bad = 1 } exit bad }
' "$README" || fail "bad marker in $README"
[ -s "$out/names" ] || fail "no <!-- readme-example: NAME --> block in $README"
names=$(cat "$out/names")
[ "$(sort "$out/names" | uniq -d)" = "" ] || fail "two blocks share a name: $(sort "$out/names" | uniq -d)"

compilers="cc:$CC"
if [ -n "$CLANG" ] && command -v "$CLANG" >/dev/null 2>&1; then compilers="$compilers clang:$CLANG"
else echo "readme-examples: note: no clang, its build left out"; fi
if [ -n "$CXX" ] && command -v "$CXX" >/dev/null 2>&1; then compilers="$compilers c++:$CXX"
else echo "readme-examples: note: no C++ compiler, its build left out"; fi

dcv=$out/phantom.dcv
"$BIN/dctvol-phantom" "$dcv" --dims $DIMS --kind ct --type u16 --bits 12 --quiet >"$out/phantom.log" 2>&1 ||
    { cat "$out/phantom.log"; fail "dctvol-phantom failed"; }

mbs() { # macro-blocks along an axis of L voxels
    local L=$1
    if [ "$L" -le 32 ]; then echo 1; else echo $(( (L - 3 + 28) / 29 )); fi
}
IFS=x read -r X Y Z <<<"$DIMS"
MBT=$(( $(mbs "$X") * $(mbs "$Y") * $(mbs "$Z") ))

check_decode() { # output file
    local o=$1 lo hi vlo vhi
    grep -qx "dims ${X}x${Y}x${Z}, $MBT macro-blocks" "$o" ||
        { cat "$o"; echo "expected: dims ${X}x${Y}x${Z}, $MBT macro-blocks"; return 1; }
    read -r lo hi vlo vhi < <(sed -nE 's/^macro-block 0: 32x32x32 voxels in \[(-?[0-9]+), (-?[0-9]+)\], index entry \[(-?[0-9]+), (-?[0-9]+)\]$/\1 \2 \3 \4/p' "$o")
    [ -n "${vhi:-}" ] || { cat "$o"; echo "no macro-block 0 line of a 32^3 block"; return 1; }
    [ "$lo" = "$vlo" ] && [ "$hi" = "$vhi" ] && [ "$lo" -lt "$hi" ] ||
        { cat "$o"; echo "decoded range [$lo, $hi] is not the index entry's [$vlo, $vhi]"; return 1; }
}

check_render() { # output file, image
    local o=$1 img=$2 w=160 h=120 hlen covered nz
    hlen=$(printf 'P6\n%d %d\n255\n' $w $h | wc -c)
    [ "$(head -c "$hlen" "$img" | od -An -c | tr -d ' \n')" = "$(printf 'P6\n%d %d\n255\n' $w $h | od -An -c | tr -d ' \n')" ] ||
        { echo "$img: not a ${w}x${h} P6 header"; return 1; }
    [ "$(wc -c <"$img")" -eq $(( hlen + w * h * 3 )) ] || { echo "$img: wrong size"; return 1; }
    nz=$(tail -c $(( w * h * 3 )) "$img" | od -An -v -tu1 | tr -s ' ' '\n' | grep -cv '^0*$')
    [ "$nz" -gt 0 ] || { echo "$img: every pixel is black"; return 1; }
    covered=$(sed -nE "s/^wrote .*, ${w}x${h}, ([0-9]+) pixels covered$/\1/p" "$o")
    [ -n "$covered" ] && [ "$covered" -gt 0 ] && [ "$covered" -le $(( w * h )) ] ||
        { cat "$o"; echo "bad or missing 'pixels covered' line"; return 1; }
    echo "    $nz non-zero bytes, $covered pixels covered"
}

args_for() {
    case $1 in
        decode) echo "$dcv" ;;
        render) echo "$dcv $out/render-$2.ppm" ;;
        *) return 1 ;;
    esac
}

nfail=0
for name in $names; do
    args_for "$name" x >/dev/null || fail "example '$name' has no check in tests/readme_examples.sh"
    for c in $compilers; do
        tag=${c%%:*}; cc=${c#*:}
        exe=$out/$name-$tag
        if [ "$tag" = c++ ]; then
            cmd="$cc $CXXWARN -Werror $SAN -Iinclude -x c++ $out/$name.c -x none $BIN/libdctvol.a -lm -o $exe"
        else
            cmd="$cc $WARN -Werror $SAN -Iinclude $out/$name.c $BIN/libdctvol.a -lm -o $exe"
        fi
        if ! $cmd >"$exe.cc.log" 2>&1; then
            cat "$exe.cc.log"; echo "FAIL $name ($tag): does not compile: $cmd"; nfail=$((nfail + 1)); continue
        fi
        # shellcheck disable=SC2046
        if ! "$exe" $(args_for "$name" "$tag") >"$exe.out" 2>&1; then
            cat "$exe.out"; echo "FAIL $name ($tag): exit status not 0"; nfail=$((nfail + 1)); continue
        fi
        case $name in
            decode) check_decode "$exe.out" ;;
            render) check_render "$exe.out" "$out/render-$tag.ppm" ;;
        esac || { echo "FAIL $name ($tag): wrong output"; nfail=$((nfail + 1)); continue; }
        echo "ok   $name ($tag): $(head -n 2 "$exe.out" | tr '\n' ' ')"
    done
done
# the fixed path gives the same pixels whatever the compiler
first=
for p in "$out"/render-*.ppm; do
    [ -f "$p" ] || continue
    if [ -z "$first" ]; then first=$p
    elif ! cmp -s "$first" "$p"; then echo "FAIL render: $p differs from $first"; nfail=$((nfail + 1)); fi
done
[ $nfail -eq 0 ] || fail "$nfail example build(s) or run(s) failed"
tags=; for c in $compilers; do tags="$tags ${c%%:*}"; done
echo "readme-examples: $(wc -l <"$out/names") README examples ($(paste -sd' ' "$out/names")) built by$tags and checked"
