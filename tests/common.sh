# tests/common.sh - what the shell tests share; sourced, not run.
#
#   test_begin NAME    make the scratch folder $W (removed on exit) and zero the counts
#   ok TEXT / bad TEXT one check passed / failed (bad shows the first lines of $W/err)
#   run NAME CMD...    CMD must succeed (its output in $W/out, $W/err)
#   ge A B             A >= B as numbers (awk, so fractions work)
#   test_end           print "N passed, M failed"; the status is non-zero if any failed
# (test_tools.sh, test_render_tools.sh, test_dicom.sh and test_hostile.sh use it; the other
# scripts still carry their own copies of these helpers.)

test_begin() {
    W=$(mktemp -d "${TMPDIR:-/tmp}/dctvol-$1.XXXXXX")
    # shellcheck disable=SC2064
    trap "rm -rf '$W'" EXIT
    pass=0
    fail=0
}

ok() {
    pass=$((pass + 1))
    echo "ok   $1"
}

bad() {
    fail=$((fail + 1))
    echo "FAIL $1"
    if [ -s "$W/err" ]; then sed 's/^/     | /' "$W/err" | head -n 5; fi
}

run() {
    local name=$1
    shift
    if "$@" >"$W/out" 2>"$W/err"; then ok "$name"; else bad "$name (exit $?)"; fi
}

ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 >= b + 0) }'; }

test_end() {
    echo "$pass passed, $fail failed"
    [ "$fail" -eq 0 ]
}
