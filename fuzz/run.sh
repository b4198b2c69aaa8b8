#!/bin/sh
# fuzz/run.sh - run one fuzz harness for a while, print a summary line, fail
# on any crash (make fuzz-run, make fuzz-afl-run; see the fuzzing section of
# the Makefile).
#
#   run.sh libfuzzer NAME BIN SECONDS DICT MAXLEN SEEDS REGRESS WORK ARTIFACTS LOGDIR
#   run.sh afl NAME BIN SECONDS DICT SEEDS OUT LOGDIR
#
# libfuzzer: BIN -max_total_time=SECONDS over the corpus WORK (new inputs
#   go there; SEEDS and REGRESS are read too); a crash, leak, timeout or
#   out-of-memory leaves its input in ARTIFACTS/ and fails the run.
# afl: afl-fuzz -V SECONDS with the seeds of SEEDS, output in OUT (started
#   afresh); fails when afl-fuzz fails or saved a crash.
# Either way one line: "NAME: N execs in S s, corpus C files, crashes K",
# then a detail line; the full log is LOGDIR/NAME[-afl].log.
set -u

mode=$1
shift

fail() {
    echo "$1: FAILED ($2)"
    exit 1
}

case $mode in
libfuzzer)
    name=$1 bin=$2 secs=$3 dict=$4 maxlen=$5 seeds=$6 regress=$7 work=$8 art=$9
    shift 9
    logdir=$1
    mkdir -p "$work" "$art" "$logdir"
    log=$logdir/$name.log
    stamp=$logdir/$name.start
    : >"$stamp"
    t0=$(date +%s)
    [ -d "$regress" ] || regress=
    "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -dict="$dict" -max_len="$maxlen" -artifact_prefix="$art/" \
        "$work" "$seeds" ${regress:+"$regress"} >"$log" 2>&1
    rc=$?
    t1=$(date +%s)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
    slow=$(sed -n 's/^stat::slowest_unit_time_sec: *//p' "$log" | tail -n 1)
    rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -n 1)
    corp=$(sed -n 's/.* corp: \([0-9]*\)\/.*/\1/p' "$log" | tail -n 1)
    cov=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' "$log" | tail -n 1)
    new=$(find "$art" -type f -newer "$stamp" | sort)
    crashes=$(printf '%s' "$new" | grep -c . || true)
    echo "$name: ${execs:-0} execs in $((t1 - t0)) s, corpus ${corp:-0} files, crashes $crashes" |
        tee "$logdir/$name.summary"
    echo "  $name: ${rate:-?} exec/s, cov ${cov:-?}, slowest unit ${slow:-?} s, peak rss ${rss:-?} MB," \
        "$(find "$work" -type f | wc -l) files in $work, log $log"
    if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
        grep -E 'invariant failed|ERROR: |SUMMARY: |runtime error|Test unit written|deadly signal' "$log" |
            head -n 20
        for f in $new; do echo "$name: failing input: $f"; done
        fail "$name" "libFuzzer exit $rc; log $log"
    fi
    ;;
afl)
    name=$1 bin=$2 secs=$3 dict=$4 seeds=$5 out=$6 logdir=$7
    command -v afl-fuzz >/dev/null 2>&1 || fail "$name" "afl-fuzz not found: apt-get install afl++"
    rm -rf "$out"
    mkdir -p "$out" "$logdir"
    log=$logdir/$name-afl.log
    t0=$(date +%s)
    AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1 AFL_NO_AFFINITY=1 \
        AFL_FAST_CAL=1 AFL_NO_WARN_INSTABILITY=1 \
        ASAN_OPTIONS=abort_on_error=1:symbolize=0:detect_leaks=0:allocator_may_return_null=1 \
        UBSAN_OPTIONS=halt_on_error=1:abort_on_error=1:symbolize=0 \
        afl-fuzz -i "$seeds" -o "$out" -V "$secs" -m none -t 2000+ -x "$dict" -- "$bin" \
        </dev/null >"$log" 2>&1
    rc=$?
    t1=$(date +%s)
    st=$out/default/fuzzer_stats
    get() { [ -f "$st" ] && sed -n "s/^$1 *: *//p" "$st" | tail -n 1; }
    execs=$(get execs_done)
    rate=$(get execs_per_sec)
    corp=$(get corpus_count)
    hangs=$(get saved_hangs)
    files=$(ls "$out/default/crashes" 2>/dev/null | grep '^id:' | sed "s#^#$out/default/crashes/#")
    crashes=$(printf '%s' "$files" | grep -c . || true)
    # a seed that crashes is skipped by afl-fuzz's dry run: count it too
    seedcrash=$(grep -c 'the program crashed with one of the test cases' "$log" || true)
    crashes=$((crashes + seedcrash))
    echo "$name: ${execs:-0} execs in $((t1 - t0)) s, corpus ${corp:-0} files, crashes $crashes" |
        tee "$logdir/$name-afl.summary"
    echo "  $name (afl-fuzz): ${rate:-?} exec/s, hangs ${hangs:-?}, out $out, log $log"
    if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
        grep -E 'PROGRAM ABORT|Location|ERROR|crashed with one of the test cases' "$log" | head -n 10
        for f in $files; do echo "$name: failing input: $f"; done
        fail "$name" "afl-fuzz exit $rc; log $log"
    fi
    ;;
*)
    echo "usage: run.sh libfuzzer|afl ..." >&2
    exit 2
    ;;
esac
