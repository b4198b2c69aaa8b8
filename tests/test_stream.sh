#!/usr/bin/env bash
# tests/test_stream.sh - dctvol-decompress reading a .dcv forward only: from a
# pipe (cat f | dctvol-decompress - out), from standard input, from a FIFO,
# and writing standard output (dctvol-decompress - - < f).
#
# Run from the repository root after `make tools`:   bash tests/test_stream.sh
# BIN=dir selects another directory of tool binaries (default build). Needs
# only bash, coreutils and gzip (its trailer gives CRC-32s for a crafted file).
#
# The reference is the same tool reading the file positionally, and in turn
# its output to a regular file (written positionally, row by row) is checked
# against its output to a pipe (written in raster order through a slab): two
# independent writers and two independent readers must agree byte for byte.
# Errors: the stream cut at offsets in every section, garbage, an empty
# input, a corrupt AC segment, AC segments out of file order, a spool file
# that cannot be written; each must exit non-zero with one line on stderr and
# leave nothing behind (no output, no temporary output, no spool file).
# `cat f | tool` is the point here: a pipe, not a redirected regular file.
# shellcheck disable=SC2002
set -eu

BIN=${BIN:-build}
for t in phantom-raw compress decompress; do
    if [ ! -x "$BIN/dctvol-$t" ]; then
        echo "test_stream.sh: $BIN/dctvol-$t missing (run make tools first)" >&2
        exit 2
    fi
done
W=$(mktemp -d "${TMPDIR:-/tmp}/dctvol-stream.XXXXXX")
trap 'rm -rf "$W"' EXIT
P="$BIN/dctvol"
mkdir "$W/tmp" "$W/out"
# The spool file goes to $TMPDIR: a directory of our own, checked empty.
export TMPDIR="$W/tmp"
pass=0
fail=0

ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() {
    fail=$((fail + 1))
    echo "FAIL $1"
    if [ -s "$W/err" ]; then sed 's/^/     | /' "$W/err" | head -n 5; fi
}

# nothing_left NAME: no spool file in $TMPDIR and only o.keep (if any) in out/.
nothing_left() {
    if [ -n "$(ls -A "$W/tmp")" ]; then bad "$1: left in TMPDIR: $(ls -A "$W/tmp")"; return 1; fi
    local e
    for e in "$W/out"/* "$W/out"/.[!.]*; do
        if [ -e "$e" ] && [ "$e" != "$W/out/o.keep" ]; then
            bad "$1: left in the output directory: ${e##*/}"
            return 1
        fi
    done
    return 0
}

# same NAME FILE REF: FILE exists and equals REF, and nothing else is left.
same() {
    if [ ! -f "$2" ]; then bad "$1: no output"; return; fi
    if ! cmp -s "$2" "$3"; then bad "$1: output differs from the reference"; return; fi
    rm -f "$2"
    if nothing_left "$1"; then ok "$1"; fi
}

# fails NAME PATTERN CMD...: CMD (a shell command string, evaluated) must exit
# non-zero, not by a signal, with one line "dctvol-decompress: ..." matching
# PATTERN on stderr, leave out/ holding only o.keep with its bytes unchanged,
# and leave TMPDIR empty.
fails() {
    local name=$1 pattern=$2 rc=0
    shift 2
    printf 'keep me\n' >"$W/out/o.keep"
    eval "$1" >"$W/stdout" 2>"$W/err" || rc=$?
    if [ "$rc" -eq 0 ]; then bad "$name: exit status 0"; return; fi
    if [ "$rc" -gt 128 ]; then bad "$name: killed by signal $((rc - 128))"; return; fi
    if [ "$(wc -l <"$W/err")" -ne 1 ]; then bad "$name: stderr is not one line"; return; fi
    if ! grep -q "^dctvol-decompress: " "$W/err"; then bad "$name: message format"; return; fi
    if ! grep -Eq -- "$pattern" "$W/err"; then bad "$name: message lacks /$pattern/"; return; fi
    if [ "$(cat "$W/out/o.keep")" != "keep me" ]; then bad "$name: existing output changed"; return; fi
    rm -f "$W/out/o.new"
    if nothing_left "$name"; then ok "$name"; fi
}

u32() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }
u64() { od -An -tu8 -j "$2" -N8 "$1" | tr -d ' '; }

# ---- inputs: every type, sizes that are and are not multiples of 8 and 29 ----------
# name dims type bits
VOLS="u8a:70x50x40:u8:8 u16a:70x50x40:u16:12 i16a:33x31x35:i16:16 one:1x1x1:u16:12
big:200x150x100:u16:12 wide8:4600x8x3:u8:8 wide16:2300x9x8:u16:16"
for v in $VOLS; do
    IFS=: read -r n d t bits <<<"$v"
    "$P-phantom-raw" "$W/$n.raw" --dims "$d" --type "$t" --bits "$bits"
    "$P-compress" "$W/$n.raw" "$W/$n.dcv" --dims "$d" --type "$t" --bits "$bits" --quiet
    "$P-decompress" "$W/$n.dcv" "$W/$n.ref"
done

# ---- the two writers agree, and sizes are right -----------------------------------------
for v in $VOLS; do
    IFS=: read -r n d t bits <<<"$v"
    IFS=x read -r X Y Z <<<"$d"
    bytes=2
    if [ "$t" = u8 ]; then bytes=1; fi
    if [ "$(wc -c <"$W/$n.ref")" -eq $((X * Y * Z * bytes)) ]; then ok "$n: file to file, size $((X * Y * Z * bytes))"; else bad "$n: size"; fi
    "$P-decompress" "$W/$n.dcv" - >"$W/out/o.new" 2>"$W/err" || true
    same "$n: file to stdout (slab writer) = file to file (row writer)" "$W/out/o.new" "$W/$n.ref"
done

# ---- streaming inputs ---------------------------------------------------------------------
for v in $VOLS; do
    IFS=: read -r n d t bits <<<"$v"
    f="$W/$n.dcv"
    ref="$W/$n.ref"
    if cat "$f" | "$P-decompress" - "$W/out/o.new" 2>"$W/err"; then
        same "$n: cat | decompress - out.raw" "$W/out/o.new" "$ref"
    else bad "$n: cat | decompress - out.raw"; fi
    if "$P-decompress" - - <"$f" 2>"$W/err" | cmp -s - "$ref"; then ok "$n: decompress - - < f | cmp"; else bad "$n: decompress - - < f"; fi
    if cat "$f" | "$P-decompress" - - 2>"$W/err" | cmp -s - "$ref"; then ok "$n: cat | decompress - - | cmp"; else bad "$n: cat | decompress - -"; fi
    # the spool in a temporary file (cap 0), and a cap between index and index + DC
    if cat "$f" | DCTVOL_STREAM_SPOOL_MEM=0 "$P-decompress" - "$W/out/o.new" 2>"$W/err"; then
        same "$n: spool in a temporary file" "$W/out/o.new" "$ref"
    else bad "$n: spool in a temporary file"; fi
    if cat "$f" | DCTVOL_STREAM_SPOOL_MEM=600 "$P-decompress" - - 2>"$W/err" | cmp -s - "$ref" &&
        nothing_left "$n: spool cap 600"; then ok "$n: spool cap 600, to stdout"; else bad "$n: spool cap 600, to stdout"; fi
    # a FIFO given by name: not seekable either
    rm -f "$W/fifo"
    mkfifo "$W/fifo"
    cat "$f" >"$W/fifo" &
    if "$P-decompress" "$W/fifo" "$W/out/o.new" 2>"$W/err"; then
        same "$n: decompress FIFO out.raw" "$W/out/o.new" "$ref"
    else bad "$n: decompress FIFO out.raw"; fi
    wait
done
rm -f "$W/fifo"

# A pipe that delivers the stream in small pieces with pauses (short reads).
f="$W/u16a.dcv"
size=$(wc -c <"$f")
if { for off in $(seq 0 3000 $((size - 1))); do
    dd if="$f" bs=1000 skip=$((off / 1000)) count=3 2>/dev/null
    sleep 0.01
done; } | "$P-decompress" - "$W/out/o.new" 2>"$W/err"; then
    same "u16a: stream in 3000-byte pieces with pauses" "$W/out/o.new" "$W/u16a.ref"
else bad "u16a: stream in pieces"; fi

# ---- cut streams, garbage, empty input ---------------------------------------------------
f="$W/u16a.dcv"
size=$(wc -c <"$f")
H=$(u32 "$f" 12)
DCO=$(u64 "$f" 160)
ACO=$(u64 "$f" 176)
M=$(u32 "$f" 148)
if [ "$DCO" -ne $((H + 48 * M)) ]; then bad "reading the layout of u16a.dcv (H $H, DC $DCO, M $M)"; fi
for L in 0 7 100 255 256 $((H - 1)) $H $((H + 47)) $((H + 48 * 5)) $((DCO - 1)) $DCO $((DCO + 3)) $((ACO - 1)) \
    $ACO $((ACO + 1000)) $(((ACO + size) / 2)) $((size - 1)); do
    head -c "$L" "$f" >"$W/cut.dcv"
    fails "cut at $L of $size: pipe to a new file" "stdin: .*(end of data|truncated)" \
        "cat '$W/cut.dcv' | '$P-decompress' - '$W/out/o.new'"
    fails "cut at $L of $size: pipe over an existing file" "stdin: .*(end of data|truncated)" \
        "cat '$W/cut.dcv' | '$P-decompress' - '$W/out/o.keep'"
    fails "cut at $L of $size: spool file" "stdin: .*(end of data|truncated)" \
        "cat '$W/cut.dcv' | DCTVOL_STREAM_SPOOL_MEM=0 '$P-decompress' - '$W/out/o.new'"
done
fails "empty input" "stdin: .*(end of data|truncated)" ": | '$P-decompress' - '$W/out/o.new'"
head -c 5000 "$W/u16a.raw" >"$W/garbage"
fails "garbage input" "stdin: .*magic" "cat '$W/garbage' | '$P-decompress' - '$W/out/o.new'"
fails "a .dcv header then garbage" "stdin: " \
    "{ head -c 300 '$f'; head -c 40000 '$W/u16a.raw'; } | '$P-decompress' - '$W/out/o.new'"

# A flipped byte in the AC section: the decoder's CRC check reports the macro-block.
cp "$f" "$W/flip.dcv"
at=$(((ACO + size) / 2))
v=$(od -An -tu1 -j "$at" -N1 "$W/flip.dcv" | tr -d ' ')
printf '%b' "\\0$(printf '%03o' $((255 - v)))" | dd of="$W/flip.dcv" bs=1 seek="$at" conv=notrunc 2>/dev/null
fails "flipped AC byte" "stdin: macro-block [0-9]+: .*checksum" "cat '$W/flip.dcv' | '$P-decompress' - '$W/out/o.new'"
fails "flipped AC byte, spool file" "stdin: macro-block [0-9]+: .*checksum" \
    "cat '$W/flip.dcv' | DCTVOL_STREAM_SPOOL_MEM=0 '$P-decompress' - '$W/out/o.new'"
fails "flipped AC byte, to stdout" "stdin: macro-block [0-9]+: .*checksum" \
    "cat '$W/flip.dcv' | '$P-decompress' - - >/dev/null"

# ---- AC segments out of file order ----------------------------------------------------------
# 90x90x90 has 3 x 3 x 3 macro-blocks of 64 blocks each, coded finely (scale
# 1/64) so that the AC section is larger than the stream window (256 KiB).
# Swap the AC segments of macro-blocks 0 and 26 in the index (offset, size,
# CRC) and redo the two entry CRCs (the gzip trailer holds the CRC-32 of its
# input): a valid file, but decoding macro-block 0 now reads the end of the AC
# section first. Read positionally it decodes; forward only it cannot, and
# must say why.
"$P-phantom-raw" "$W/sw.raw" --dims 90x90x90 --type u16 --bits 12
"$P-compress" "$W/sw.raw" "$W/sw.dcv" --dims 90x90x90 --type u16 --bits 12 --scale 0.015625 --quiet
H=$(u32 "$W/sw.dcv" 12)
ACS=$(u64 "$W/sw.dcv" 184)
if [ "$ACS" -gt $((3 * 262144 / 2)) ]; then ok "sw.dcv: AC section $ACS bytes, well over the window"; else bad "sw.dcv: AC section only $ACS bytes"; fi
cp "$W/sw.dcv" "$W/swap.dcv"
put() { dd of="$W/swap.dcv" bs=1 seek="$1" conv=notrunc 2>/dev/null; }
get() { dd if="$W/sw.dcv" bs=1 skip="$1" count="$2" 2>/dev/null; }
for e in 0 26; do
    o=$((H + 48 * e))
    other=$((H + 48 * (26 - e)))
    get $((other + 8)) 8 | put $((o + 8))
    get $((other + 20)) 4 | put $((o + 20))
    get $((other + 28)) 4 | put $((o + 28))
    dd if="$W/swap.dcv" bs=1 skip="$o" count=44 2>/dev/null | gzip -c | tail -c 8 | head -c 4 | put $((o + 44))
done
if [ "$(u64 "$W/swap.dcv" $((H + 8)))" -gt "$(u64 "$W/swap.dcv" $((H + 48 + 8)))" ] &&
    "$P-decompress" "$W/swap.dcv" "$W/swap.ref" 2>"$W/err"; then
    ok "swapped AC segments: decodes from the file"
else
    bad "swapped AC segments: the crafted file does not decode from the file"
fi
rm -f "$W/swap.ref"
fails "swapped AC segments: forward only, a clear message" "stdin: macro-block 1: .*not in file order" \
    "cat '$W/swap.dcv' | '$P-decompress' - '$W/out/o.new'"

# ---- output and spool failures ---------------------------------------------------------------
fails "output /dev/full" "write failed" "cat '$W/big.dcv' | '$P-decompress' - /dev/full"
fails "stdout /dev/full" "write failed" "cat '$W/big.dcv' | '$P-decompress' - - >/dev/full"
fails "output in a missing directory" "cannot create" "cat '$W/big.dcv' | '$P-decompress' - '$W/out/no/such/o'"
# Files may not grow past 1 KiB (SIGXFSZ ignored: writes fail with EFBIG). The
# spool (index 48 x 168 bytes, DC) is written before the first output byte.
spool=$(($(u64 "$W/big.dcv" 176) - $(u32 "$W/big.dcv" 12)))
if [ "$spool" -gt 4096 ]; then ok "big.dcv spools $spool bytes"; else bad "big.dcv spools only $spool bytes"; fi
fails "spool file write fails (EFBIG)" "temporary spool file: write failed" \
    "cat '$W/big.dcv' | ( ulimit -f 1; trap '' XFSZ; DCTVOL_STREAM_SPOOL_MEM=0 exec '$P-decompress' - '$W/out/o.new' )"
fails "spool in memory, output write fails (EFBIG)" "write failed" \
    "cat '$W/big.dcv' | ( ulimit -f 1; trap '' XFSZ; exec '$P-decompress' - '$W/out/o.new' )"
fails "spool directory missing" "cannot create a temporary spool file" \
    "cat '$W/big.dcv' | TMPDIR='$W/tmp/none' DCTVOL_STREAM_SPOOL_MEM=0 '$P-decompress' - '$W/out/o.new'"
fails "bad DCTVOL_STREAM_SPOOL_MEM" "DCTVOL_STREAM_SPOOL_MEM" \
    "cat '$W/big.dcv' | DCTVOL_STREAM_SPOOL_MEM=lots '$P-decompress' - '$W/out/o.new'"

# ---- usage -------------------------------------------------------------------------------------
if "$P-decompress" --help | grep -q 'IN.dcv|-'; then ok "--help names -"; else bad "--help"; fi
rc=0
"$P-decompress" -x "$W/out/o.new" 2>"$W/err" || rc=$?
if [ "$rc" -eq 2 ]; then ok "an option that is not - is a usage error"; else bad "-x: exit $rc"; fi
rm -f "$W/out/o.keep"
nothing_left "end" >/dev/null || true

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
