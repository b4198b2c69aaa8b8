#!/usr/bin/env bash
# tests/test_tools_faults.sh - the tools when their output cannot be written
# or their input is cut short: no partial output, no temporary file, and an
# existing output file never damaged.
#
# Run from the repository root after `make tools`:  bash tests/test_tools_faults.sh
# BIN=dir selects another directory of tool binaries (default build).
#
# For every tool that writes a file (dctvol-phantom-raw, -compress,
# -decompress, -slice, -render on a .dcv and on raw data) and every way of
# failing to write it:
#   - writes failing with EFBIG ((ulimit -f 1; trap '' XFSZ; ...): the first
#     KiB goes through, then every write fails);
#   - /dev/full (ENOSPC; a device is written in place, no temporary file);
#   - an output directory that refuses new files (chmod 555; as root, whom
#     permissions do not stop, /sys), an output path in a missing directory,
#     under a regular file, or naming a directory;
#   - SIGTERM and SIGHUP while the output is being written;
# the tool must exit non-zero with exactly one line on stderr, "dctvol-NAME:
# ..." naming the problem, and leave the output's directory as it was: no
# output file, no temporary ".NAME.XXXXXX" (the tools write under such a
# name and rename it when complete, examples/tool_out.c), and an output file
# that existed before (made here with known content) unchanged. The same for
# inputs cut short: .dcv files truncated at every part boundary (header,
# tables, index, DC and AC sections) for dctvol-decompress, -slice, -render
# and -info --check; raw and NRRD (raw, gzip) inputs of dctvol-compress and
# raw inputs of dctvol-render truncated at several lengths. Also a report on
# stdout that cannot be written (stdout on /dev/full) must fail.
# Prints "N passed, M failed, S skipped" and exits non-zero when anything
# failed.
# Directory listings compare plain names made here: ls is fine.
# shellcheck disable=SC2012
set -eu

BIN=${BIN:-build}
for t in phantom-raw compress decompress info slice render compare compare-raw; do
    if [ ! -x "$BIN/dctvol-$t" ]; then
        echo "test_tools_faults.sh: $BIN/dctvol-$t missing (run make tools first)" >&2
        exit 2
    fi
done
W=$(mktemp -d "${TMPDIR:-/tmp}/dctvol-faults.XXXXXX")
cleanup() {
    chmod -R u+w "$W" 2>/dev/null || true
    rm -rf "$W"
}
trap cleanup EXIT
pass=0
fail=0
skip=0

ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() {
    fail=$((fail + 1))
    echo "FAIL $1"
    if [ -s "$W/err" ]; then sed 's/^/     | /' "$W/err" | head -n 5; fi
}
skipped() { skip=$((skip + 1)); echo "skip $1"; }

P="$BIN/dctvol"
D=70x50x40
RAW=(--dims "$D" --type u16 --bits 12)

# ---- inputs ------------------------------------------------------------------------
"$P-phantom-raw" "$W/p.raw" --dims $D
"$P-compress" "$W/p.raw" "$W/p.dcv" "${RAW[@]}" --quiet
"$P-phantom-raw" "$W/wide.raw" --dims 256x256x8 --type u8
"$P-compress" "$W/wide.raw" "$W/wide.dcv" --dims 256x256x8 --type u8 --quiet
nrrd_head() { # encoding
    printf 'NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 70 50 40\nencoding: %s\nendian: little\n\n' "$1"
}
{ nrrd_head raw; cat "$W/p.raw"; } >"$W/p.nrrd"
{ nrrd_head gzip; gzip -c "$W/p.raw"; } >"$W/pgz.nrrd"
mkdir "$W/out"

# The jobs that write a file: job NAME OUT runs it (stdout and stderr as the
# caller redirects them). Each output is well over 1 KiB.
JOBS="phantom-raw compress compress-nrrd decompress slice render render-raw"
job() {
    local name=$1 out=$2
    case $name in
    phantom-raw) "$P-phantom-raw" "$out" --dims $D ;;
    compress) "$P-compress" "$W/p.raw" "$out" "${RAW[@]}" --quiet ;;
    compress-nrrd) "$P-compress" "$W/pgz.nrrd" "$out" --bits 12 --quiet ;;
    decompress) "$P-decompress" "$W/p.dcv" "$out" ;;
    slice) "$P-slice" "$W/wide.dcv" "$out" --axis z --index 4 ;;
    render) "$P-render" "$W/p.dcv" "$out" --size 160x160 --preset phantom --view 30,20 ;;
    render-raw) "$P-render" "$W/p.raw" "$out" "${RAW[@]}" --size 160x160 --preset phantom --view 30,20 ;;
    esac
}
tool_of() { case $1 in compress-nrrd) echo compress ;; render-raw) echo render ;; *) echo "$1" ;; esac; }

# ---- the jobs work, through a temporary name -----------------------------------------
for j in $JOBS; do
    rm -f "$W/out/"* "$W/out/".[!.]* 2>/dev/null || true
    if job "$j" "$W/out/o" >"$W/stdout" 2>"$W/err" && [ "$(wc -c <"$W/out/o")" -gt 4096 ] &&
        [ "$(ls -A "$W/out")" = o ]; then
        ok "$j writes its output (and nothing else)"
    else
        bad "$j: the job itself fails or leaves other files: $(ls -A "$W/out" | tr '\n' ' ')"
    fi
done
# The mode a plain fopen would give (tool_out.c uses mkstemp, then fchmod).
want_mode=$(printf '%o' $((0666 & ~$(umask))))
got_mode=$(stat -c %a "$W/out/o")
if [ "$got_mode" = "$want_mode" ]; then ok "output mode $got_mode (0666 & ~umask)"; else bad "output mode $got_mode, want $want_mode"; fi
# Replacing a file keeps its mode (a private 0600 scan stays private; set-ID bits are dropped).
for m in 600 640 4755; do
    rm -f "$W/out/"*
    printf 'old\n' >"$W/out/o"
    chmod "$m" "$W/out/o"
    job decompress "$W/out/o" >"$W/stdout" 2>"$W/err" || true
    want=$(printf '%o' $((0$m & 0777)))
    got=$(stat -c %a "$W/out/o")
    if [ "$got" = "$want" ] && [ "$(wc -c <"$W/out/o")" -gt 4096 ]; then
        ok "replacing a $m file: the new one is $got"
    else
        bad "replacing a $m file: mode $got (want $want), $(wc -c <"$W/out/o") bytes"
    fi
done

# ---- the check ---------------------------------------------------------------------------

# fails NAME TOOL PATTERN OUT DIRCHECK CMD...: CMD must exit non-zero with one
# line "dctvol-TOOL: ..." matching PATTERN (grep -E) on stderr, and the
# directory of OUT must hold afterwards exactly what it held before (OUT, if
# it existed, with the same bytes). DIRCHECK "-" skips the directory check
# (a device, a directory the test cannot list).
fails() {
    local name=$1 tool=$2 pattern=$3 out=$4 dircheck=$5 rc=0 dir
    shift 5
    dir=$(dirname "$out")
    if [ "$dircheck" != - ]; then
        ls -A "$dir" | LC_ALL=C sort >"$W/before"
        if [ -f "$out" ]; then cp "$out" "$W/saved"; else rm -f "$W/saved"; fi
    fi
    "$@" >"$W/stdout" 2>"$W/err" || rc=$?
    if [ "$rc" -eq 0 ]; then bad "$name: exit status 0"; return; fi
    if [ "$rc" -gt 128 ]; then bad "$name: killed by signal $((rc - 128))"; return; fi
    if [ "$(wc -l <"$W/err")" -ne 1 ]; then bad "$name: stderr is not one line"; return; fi
    if ! grep -q "^dctvol-$tool: " "$W/err"; then bad "$name: message format"; return; fi
    if ! grep -Eq -- "$pattern" "$W/err"; then bad "$name: message lacks /$pattern/"; return; fi
    if [ "$dircheck" != - ]; then
        ls -A "$dir" | LC_ALL=C sort >"$W/after"
        if ! cmp -s "$W/before" "$W/after"; then
            bad "$name: directory changed: $(diff "$W/before" "$W/after" | grep '^[<>]' | tr '\n' ' ')"
            return
        fi
        if [ -f "$W/saved" ] && ! cmp -s "$W/saved" "$out"; then bad "$name: existing output changed"; return; fi
    fi
    ok "$name"
}

# both NAME TOOL PATTERN OUT CMD...: fails, once with no OUT and once with an
# OUT made beforehand (with known content) that must survive untouched.
both() {
    local name=$1 tool=$2 pattern=$3 out=$4
    shift 4
    rm -f "$out"
    fails "$name" "$tool" "$pattern" "$out" dir "$@"
    printf 'keep me\n' >"$out"
    fails "$name, existing output kept" "$tool" "$pattern" "$out" dir "$@"
    rm -f "$out"
}

efbig() { (
    ulimit -f 1
    trap '' XFSZ
    "$@"
); }

# ---- output write failures -------------------------------------------------------------
rm -f "$W/out/"*
# decompress and phantom-raw report a failed fwrite as "write failed", compress
# an I/O error of its write callback, the PNG writers libpng's "Write Error",
# and all of them a failure of the final flush with strerror.
WFAIL="write failed|File too large|No space left|I/O error|[Ww]rite [Ee]rror"
for j in $JOBS; do
    t=$(tool_of "$j")
    both "$j: writes fail with EFBIG" "$t" "$WFAIL" "$W/out/o" efbig job "$j" "$W/out/o"
    fails "$j: output /dev/full" "$t" "$WFAIL" /dev/full - job "$j" /dev/full
    fails "$j: output in a missing directory" "$t" "cannot create" "$W/out/no/such/o" - job "$j" "$W/out/no/such/o"
    fails "$j: output under a regular file" "$t" "cannot create" "$W/p.raw/o" - job "$j" "$W/p.raw/o"
done
mkdir "$W/out/sub"
for j in $JOBS; do
    t=$(tool_of "$j")
    fails "$j: output names a directory" "$t" "is a directory" "$W/out/sub" dir job "$j" "$W/out/sub"
    fails "$j: output names a directory, with a slash" "$t" "is a directory" "$W/out/sub/" - job "$j" "$W/out/sub/"
done
rmdir "$W/out/sub"

# A directory that refuses new files.
if [ "$(id -u)" -ne 0 ]; then
    mkdir "$W/ro"
    printf 'keep me\n' >"$W/ro/kept"
    chmod 555 "$W/ro"
    for j in $JOBS; do
        t=$(tool_of "$j")
        fails "$j: read-only directory" "$t" "cannot create" "$W/ro/new" dir job "$j" "$W/ro/new"
        fails "$j: read-only directory, existing output kept" "$t" "cannot create" "$W/ro/kept" dir job "$j" "$W/ro/kept"
    done
    chmod 755 "$W/ro"
elif [ -d /sys ] && ! touch /sys/.dctvol-probe 2>/dev/null; then
    for j in $JOBS; do
        t=$(tool_of "$j")
        fails "$j: directory refusing new files (/sys, running as root)" "$t" "cannot create" /sys/dctvol-test.out - \
            job "$j" /sys/dctvol-test.out
    done
    skipped "read-only directory with an existing output: running as root, permissions do not apply"
else
    skipped "read-only directory: running as root and no directory refuses new files"
fi

# ---- signals while writing ----------------------------------------------------------------
# A large picture rendered band by band is written for seconds: kill the tool
# while its temporary file exists. Background jobs of a script ignore SIGINT,
# so SIGTERM and SIGHUP. A signal ignored when the script started (nohup,
# some CI runners) stays ignored in the tool, which then rightly does not
# react to it: env --default-signal (coreutils 8.31) restores the default.
# Every signal whose default ends the process (ulimit -c 0: no core files from QUIT, XCPU).
sigs="TERM HUP QUIT ALRM PIPE XCPU XFSZ VTALRM PROF USR1 USR2"
reset_sig=()
if env --default-signal="$(echo $sigs | tr ' ' ,)" true 2>/dev/null; then
    reset_sig=(env --default-signal="$(echo $sigs | tr ' ' ,)")
fi
ulimit -c 0 2>/dev/null || true
for sig in $sigs; do
    printf 'keep me\n' >"$W/out/sig.png"
    ls -A "$W/out" | LC_ALL=C sort >"$W/before"
    "${reset_sig[@]}" "$P-render" "$W/p.dcv" "$W/out/sig.png" --size 3000x3000 --step 0.1 --tile 3000x16 --preset phantom \
        >/dev/null 2>"$W/err" &
    pid=$!
    seen=""
    for _ in $(seq 1 100); do
        for tmp in "$W/out"/.sig.png.*; do
            if [ -e "$tmp" ]; then seen=${tmp##*/}; fi
        done
        if [ -n "$seen" ]; then break; fi
        sleep 0.05
    done
    sleep 0.2
    if kill -s "$sig" "$pid" 2>/dev/null; then
        rc=0
        wait "$pid" 2>/dev/null || rc=$?
        ls -A "$W/out" | LC_ALL=C sort >"$W/after"
        if [ -z "$seen" ]; then
            bad "SIG$sig: no temporary .sig.png.XXXXXX seen while writing"
        elif [ "$rc" -ne $((128 + $(kill -l "$sig"))) ]; then
            bad "SIG$sig: exit status $rc"
        elif ! cmp -s "$W/before" "$W/after"; then
            bad "SIG$sig: directory changed: $(diff "$W/before" "$W/after" | grep '^[<>]' | tr '\n' ' ')"
        elif [ "$(cat "$W/out/sig.png")" != "keep me" ]; then
            bad "SIG$sig: existing output changed"
        else
            ok "SIG$sig while writing (temporary $seen): removed, existing output kept"
        fi
    else
        wait "$pid" 2>/dev/null || true
        skipped "SIG$sig: the render finished before it could be killed"
    fi
    rm -f "$W/out/sig.png"
done

# ---- inputs cut short -----------------------------------------------------------------------
u32() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }
u64() { od -An -tu8 -j "$2" -N8 "$1" | tr -d ' '; }
size=$(wc -c <"$W/p.dcv")
H=$(u32 "$W/p.dcv" 12)
DCO=$(u64 "$W/p.dcv" 160)
ACO=$(u64 "$W/p.dcv" 176)
if [ "$DCO" -ne $((H + 48 * 12)) ]; then bad "reading the layout of p.dcv (H $H, DC $DCO)"; fi
cuts="0 7 100 255 256 $((H - 1)) $H $((H + 47)) $((H + 48 * 5)) $((DCO - 1)) $DCO $((DCO + 3)) $((ACO - 1)) $ACO $((ACO + 1000)) $(((ACO + size) / 2)) $((size - 1))"
ncut=0
for L in $cuts; do
    head -c "$L" "$W/p.dcv" >"$W/cut.dcv"
    fails "decompress, .dcv cut at $L of $size" decompress "cut.dcv: " "$W/out/o.raw" dir "$P-decompress" "$W/cut.dcv" "$W/out/o.raw"
    printf 'keep me\n' >"$W/out/o.raw"
    fails "decompress, .dcv cut at $L, existing output kept" decompress "cut.dcv: " "$W/out/o.raw" dir \
        "$P-decompress" "$W/cut.dcv" "$W/out/o.raw"
    rm -f "$W/out/o.raw"
    # the slice through the last z layer of macro-blocks: it reads the end of the file
    fails "slice, .dcv cut at $L" slice "cut.dcv: " "$W/out/o.png" dir "$P-slice" "$W/cut.dcv" "$W/out/o.png" --axis z --index 39
    fails "render, .dcv cut at $L" render "cut.dcv: " "$W/out/o.png" dir \
        "$P-render" "$W/cut.dcv" "$W/out/o.png" --size 64x64 --preset phantom --no-skip
    fails "info --check, .dcv cut at $L" info "cut.dcv: " - - "$P-info" "$W/cut.dcv" --check
    ncut=$((ncut + 1))
done
echo "     ($ncut cuts of the .dcv, each for 4 tools)"
rawsize=$(wc -c <"$W/p.raw")
for L in 0 1 4096 $((rawsize / 2)) $((rawsize - 1)); do
    head -c "$L" "$W/p.raw" >"$W/cut.raw"
    both "compress, raw cut at $L of $rawsize" compress "cut.raw: .*$L bytes" "$W/out/o.dcv" \
        "$P-compress" "$W/cut.raw" "$W/out/o.dcv" "${RAW[@]}" --quiet
    fails "render, raw cut at $L" render "cut.raw" "$W/out/o.png" dir \
        "$P-render" "$W/cut.raw" "$W/out/o.png" "${RAW[@]}" --size 64x64 --preset phantom
done
nsize=$(wc -c <"$W/p.nrrd")
for L in 100 $((nsize / 2)) $((nsize - 1)); do
    head -c "$L" "$W/p.nrrd" >"$W/cut.nrrd"
    both "compress, raw NRRD cut at $L of $nsize" compress "cut.nrrd: " "$W/out/o.dcv" \
        "$P-compress" "$W/cut.nrrd" "$W/out/o.dcv" --bits 12 --quiet
done
gsize=$(wc -c <"$W/pgz.nrrd")
for L in 120 $((gsize / 3)) $((gsize - 64)); do
    head -c "$L" "$W/pgz.nrrd" >"$W/cut.nrrd"
    both "compress, gzip NRRD cut at $L of $gsize" compress "cut.nrrd: " "$W/out/o.dcv" \
        "$P-compress" "$W/cut.nrrd" "$W/out/o.dcv" --bits 12 --quiet
done
# Cut in the gzip trailer (CRC-32 and length of the data, 8 bytes) and the last
# deflate byte: every voxel is there, but the stream is incomplete and its
# CRC unchecked: examples/readers/input.c asks zlib for the end of the stream
# after the last slice, so this is caught.
for L in $((gsize - 9)) $((gsize - 8)) $((gsize - 1)); do
    head -c "$L" "$W/pgz.nrrd" >"$W/cut.nrrd"
    both "compress, gzip NRRD cut at $L of $gsize (gzip trailer)" compress "cut.nrrd: " "$W/out/o.dcv" \
        "$P-compress" "$W/cut.nrrd" "$W/out/o.dcv" --bits 12 --quiet
done
# A damaged trailer CRC is caught (zlib checks it when the bytes are there).
cp "$W/pgz.nrrd" "$W/crc.nrrd"
printf '\000\000\000\000' | dd of="$W/crc.nrrd" bs=1 seek=$((gsize - 8)) conv=notrunc 2>/dev/null
both "compress, gzip NRRD with a wrong CRC-32" compress "crc.nrrd: .*(check|CRC|crc)" "$W/out/o.dcv" \
    "$P-compress" "$W/crc.nrrd" "$W/out/o.dcv" --bits 12 --quiet

# An input that is a directory.
mkdir "$W/indir"
fails "decompress, input a directory" decompress "indir: " "$W/out/o.raw" dir "$P-decompress" "$W/indir" "$W/out/o.raw"
fails "slice, input a directory" slice "indir: " "$W/out/o.png" dir "$P-slice" "$W/indir" "$W/out/o.png" --axis z --index 0
fails "compress, input a directory" compress "indir: " "$W/out/o.dcv" dir "$P-compress" "$W/indir" "$W/out/o.dcv" "${RAW[@]}"
fails "info, input a directory" info "indir: " - - "$P-info" "$W/indir"

# ---- reports on stdout that cannot be written ----------------------------------------------
# must_report NAME TOOL CMD...: stdout is /dev/full; the tool must fail with one line.
must_report() {
    local name=$1 tool=$2 rc=0
    shift 2
    "$@" >/dev/full 2>"$W/err" || rc=$?
    if [ "$rc" -ne 0 ] && [ "$(wc -l <"$W/err")" -eq 1 ] && grep -q "^dctvol-$tool: " "$W/err"; then
        ok "$name"
    else
        bad "$name (exit $rc)"
    fi
}
"$P-render" "$W/p.dcv" "$W/out/r.png" --size 64x64 --preset phantom
must_report "render --stats, stdout full" render "$P-render" "$W/p.dcv" "$W/out/o.png" --size 64x64 --preset phantom --stats
rm -f "$W/out/o.png"
must_report "compare, stdout full" compare "$P-compare" "$W/out/r.png" "$W/out/r.png"
must_report "render --print-preset, stdout full" render "$P-render" --print-preset ct-bone
must_report "info, stdout full" info "$P-info" "$W/p.dcv"
must_report "info --check --summary, stdout full" info "$P-info" "$W/p.dcv" --check --summary
must_report "compress report, stdout full" compress "$P-compress" "$W/p.raw" "$W/out/o.dcv" "${RAW[@]}"
must_report "compare-raw, stdout full" compare-raw "$P-compare-raw" "$W/p.raw" "$W/p.raw" "${RAW[@]}"
rm -f "$W/out/"*

echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
