#!/usr/bin/env bash
# tests/coverage.sh - line and branch coverage of lib/ from all the tests.
#
#   bash tests/coverage.sh [BUILD_DIR]        (make coverage; BUILD_DIR default build-cov)
#
# Builds the library, every unit test (tests/test_*.c) and the tools with gcc
# --coverage -O0 in BUILD_DIR, and the library with -DDCTVOL_NO_SIMD in
# BUILD_DIR/nosimd, clears the counters, runs the unit tests, the IDCT,
# codec, encoder-kernel and golden tests against the portable library, the tools' scripts
# (tests/test_tools.sh, tests/test_render_tools.sh, with BIN=BUILD_DIR) and
# the fuzz regression replay (make fuzz-replay) if the Makefile has it, then
# reads the library's counters with gcov -b -c and prints, for
# each file of lib/ (the .c files, and the headers whose inline functions are
# compiled into several of them, merged line by line), the lines executed
# and the branch outcomes taken at least once, and the total over lib/:
#
#   coverage lib/: lines 96.1% (N/M), branches 87.3% (N/M)
#
# Exits non-zero when a test fails, or when the total is below COV_MIN_LINES
# or COV_MIN_BRANCHES percent (defaults 95 and 85; 0 disables a check).
# Environment: MAKE (make), GCOV (gcov: the one of the gcc that builds), CC
# (gcc), JOBS (2); COV_REPORT_ONLY=1 only reads the counters of an earlier run.
set -eu

B=${1:-build-cov}
MAKE=${MAKE:-make}
GCOV=${GCOV:-gcov}
CC=${CC:-gcc}
JOBS=${JOBS:-2}
MIN_LINES=${COV_MIN_LINES:-95}
MIN_BRANCHES=${COV_MIN_BRANCHES:-85}
cd "$(dirname "$0")/.."

case $($CC --version 2>/dev/null | head -n 1) in
*clang*) echo "coverage.sh: CC=$CC is clang; gcov needs gcc's --coverage" >&2; exit 2 ;;
esac

# mk DIR EXTRA_CFLAGS TARGET...: make in DIR with coverage.
mk() {
    local dir=$1 extra=$2
    shift 2
    $MAKE --no-print-directory -j"$JOBS" BUILD="$dir" CC="$CC" OPT=-O0 SAN=--coverage \
        CFLAGS="${CFLAGS:-} $extra" "$@"
}

# The portable build (-DDCTVOL_NO_SIMD, as on a CPU without AVX2) runs the
# tests of the IDCT, the codec, the encoder's kernels and the golden hashes,
# so that the portable kernels that the default build never takes on an
# AVX2 host are measured too.
P=$B/nosimd
tests=$(ls tests/test_*.c | sed "s#tests/\\(.*\\)\\.c#$B/tests/\\1#")
ptests="$P/tests/test_idct $P/tests/test_codec $P/tests/test_encode $P/tests/test_golden"
fail=0
if [ "${COV_REPORT_ONLY:-0}" = 1 ]; then
    echo "== coverage: the counters already in $B (COV_REPORT_ONLY=1)"
else
    echo "== coverage: build in $B (gcc --coverage -O0) and $P (-DDCTVOL_NO_SIMD)"
    # shellcheck disable=SC2086
    mk "$B" "" lib tools $tests
    # shellcheck disable=SC2086
    mk "$P" -DDCTVOL_NO_SIMD lib $ptests
    find "$B" -name '*.gcda' -delete

    for t in $tests $ptests; do
        echo "== $t"
        "$t" || fail=1
    done
    echo "== tests/test_tools.sh"
    BIN=$B bash tests/test_tools.sh || fail=1
    echo "== tests/test_render_tools.sh"
    BIN=$B bash tests/test_render_tools.sh || fail=1
    if grep -q '^fuzz-replay:' Makefile; then
        echo "== make fuzz-replay"
        mk "$B" "" fuzz-replay || fail=1
    fi
    if [ $fail -ne 0 ]; then
        echo "coverage: a test FAILED (counts below are partial)"
    fi
fi

# gcov over the library's objects only, of both builds (the code that ships;
# test_idct.c also compiles a differently configured copy of lib/idct.c,
# which is not counted), annotated output on stdout; keep lib/.
echo "== gcov"
report=$B/coverage.txt
find "$B/obj/lib" "$P/obj/lib" -name '*.gcda' | sort | while read -r gcda; do
    $GCOV -b -c -t -o "$(dirname "$gcda")" "${gcda%.gcda}" 2>/dev/null || true
done | awk -v report="$report" -v minl="$MIN_LINES" -v minb="$MIN_BRANCHES" '
# Annotated lines are "count:line:text" (count "-" = no code, "#####" or
# "=====" = never run); "branch N taken C" / "branch N never executed"
# follow the line they belong to. Files are merged over translation units:
# a line counts as run, a branch outcome as taken, if it was in any.
/^ *-: *0:Source:/ { sub(/^ *-: *0:Source:/, ""); file = $0; keep = (file ~ /^lib\/[^\/]*\.[ch]$/); next }
!keep { next }
/^branch / {
    if (line == "") next
    nb[file SUBSEP line]++
    key = file SUBSEP line SUBSEP nb[file SUBSEP line]
    if (!(key in bt)) { bt[key] = 0; bfile[key] = file }
    if ($3 == "taken" && $4 + 0 > 0) bt[key] = 1
    next
}
/^(call|function) / { next }
/^ *[-#=0-9]+[*]?: *[0-9]+:/ {
    split($0, fld, ":")
    c = fld[1]; gsub(/ /, "", c); sub(/[*]$/, "", c)
    ln = fld[2] + 0
    line = ln
    if (c == "-") next
    k = file SUBSEP ln
    if (!(k in lrun)) { lrun[k] = 0; lfile[k] = file }
    if (c !~ /^[#=]/ && c + 0 > 0) lrun[k] = 1
    # a new annotated line restarts the branch numbering for it
    nb[file SUBSEP ln] = 0
    next
}
END {
    for (k in lrun) { L[lfile[k]]++; if (lrun[k]) LR[lfile[k]]++; files[lfile[k]] = 1 }
    for (k in bt) { Bn[bfile[k]]++; if (bt[k]) BT[bfile[k]]++; files[bfile[k]] = 1 }
    n = 0
    for (nm in files) names[++n] = nm
    for (i = 2; i <= n; i++) { v = names[i]; for (j = i - 1; j >= 1 && names[j] > v; j--) names[j + 1] = names[j]; names[j + 1] = v }
    tl = tlr = tb = tbt = 0
    printf "" > report
    for (i = 1; i <= n; i++) {
        nm = names[i]
        l = L[nm] + 0; lr = LR[nm] + 0; b = Bn[nm] + 0; bt_ = BT[nm] + 0
        tl += l; tlr += lr; tb += b; tbt += bt_
        s = sprintf("coverage %-24s lines %6.2f%% (%d/%d), branches %6.2f%% (%d/%d)", nm ":", l ? 100 * lr / l : 100, lr, l,
                    b ? 100 * bt_ / b : 100, bt_, b)
        print s; print s >> report
    }
    pl = tl ? 100 * tlr / tl : 0; pb = tb ? 100 * tbt / tb : 0
    s = sprintf("coverage lib/: lines %.1f%% (%d/%d), branches %.1f%% (%d/%d)", pl, tlr, tl, pb, tbt, tb)
    print s; print s >> report
    bad = 0
    if (minl + 0 > 0 && pl < minl) { print "coverage: lines below " minl "%"; bad = 1 }
    if (minb + 0 > 0 && pb < minb) { print "coverage: branches below " minb "%"; bad = 1 }
    exit bad
}' || fail=1
echo "coverage: per-line detail: $GCOV -b -c -o $B/obj/lib lib/FILE.c (writes FILE.c.gcov here)"
exit $fail
