#!/usr/bin/env bash
# tests/test_tools.sh - end-to-end test of the dctvol command-line tools.
#
# Run from the repository root after `make tools`:   bash tests/test_tools.sh
# BIN=dir selects another directory of tool binaries (default build).
# Makes every input itself (phantom, NRRD headers with printf, gzip), checks
# round trips against dctvol-compare-raw, and checks that every failure gives
# a non-zero exit, one line on stderr naming the tool and the file, and no
# output file (nor a leftover temporary file). Prints "N passed, M failed" and
# exits non-zero when anything failed.
set -eu

BIN=${BIN:-build}
for t in phantom-raw compress decompress info slice compare-raw; do
    if [ ! -x "$BIN/dctvol-$t" ]; then
        echo "test_tools.sh: $BIN/dctvol-$t missing (run make tools first)" >&2
        exit 2
    fi
done
# shellcheck source=tests/common.sh
. "$(dirname "$0")/common.sh"
test_begin tools

# must_fail NAME TOOL PATTERN OUTPUT CMD...: non-zero exit, exactly one line on
# stderr starting "dctvol-TOOL: " and matching PATTERN (grep -E), and OUTPUT
# (if not "-") absent along with any temporary ".OUTPUT.*" beside it.
must_fail() {
    local name=$1 tool=$2 pattern=$3 output=$4 rc=0
    shift 4
    if [ "$output" != - ]; then rm -f "$output"; fi
    "$@" >"$W/out" 2>"$W/err" || rc=$?
    if [ "$rc" -eq 0 ]; then bad "$name: exit status 0"; return; fi
    if [ "$(wc -l <"$W/err")" -ne 1 ]; then bad "$name: stderr is not one line"; return; fi
    if ! grep -q "^dctvol-$tool: " "$W/err"; then bad "$name: message format"; return; fi
    if ! grep -Eq -- "$pattern" "$W/err"; then bad "$name: message lacks /$pattern/"; return; fi
    if [ "$output" != - ]; then
        if [ -e "$output" ]; then bad "$name: $output left behind"; return; fi
        for tmp in "$(dirname "$output")/.$(basename "$output")".*; do
            if [ -e "$tmp" ]; then bad "$name: temporary file $tmp left behind"; return; fi
        done
    fi
    ok "$name"
}

# field FILE KEY: the word after the words KEY in FILE (first match, without
# a trailing comma), e.g. field stats "max error".
field() {
    awk -v key="$2" '{
        n = split(key, k, " ")
        for (i = 1; i + n <= NF; i++) {
            for (j = 1; j <= n && $(i + j - 1) == k[j]; j++) ;
            if (j > n) { v = $(i + n); sub(/,$/, "", v); print v; exit }
        }
    }' "$1"
}


# flip FILE OFFSET: invert one byte in place.
flip() {
    local v
    v=$(od -An -tu1 -j "$2" -N1 "$1" | tr -d ' ')
    printf '%b' "\\0$(printf '%03o' $((255 - v)))" | dd of="$1" bs=1 seek="$2" conv=notrunc 2>/dev/null
}

png_sig() { [ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" = 89504e470d0a1a0a ]; }

P="$BIN/dctvol"
D=70x50x40 # not a multiple of 8 or 32 on any axis
N=$((70 * 50 * 40))

# ---- help -------------------------------------------------------------------
for t in phantom-raw compress decompress info slice compare-raw; do
    if "$P-$t" --help >"$W/out" 2>"$W/err" && grep -q "^usage: dctvol-$t" "$W/out"; then
        ok "$t --help"
    else
        bad "$t --help"
    fi
done

# ---- round trips, the three types -------------------------------------------
run "phantom-raw u16/12" "$P-phantom-raw" "$W/p16.raw" --dims $D
if [ "$(wc -c <"$W/p16.raw")" -eq $((2 * N)) ]; then ok "phantom-raw size"; else bad "phantom-raw size"; fi
run "compress u16/12 s=0.5" "$P-compress" "$W/p16.raw" "$W/p16.dcv" --dims $D --type u16 --bits 12 --scale 0.5
cp "$W/out" "$W/p16.stats"
run "decompress u16" "$P-decompress" "$W/p16.dcv" "$W/p16.out"
# The bits in use: the phantom's 12-bit values declared as 16 bits get a warning (steps 16x
# coarser) and a PSNR against the data's range besides the declared peak; the right --bits none.
if [ ! -s "$W/err" ] && grep -q "12 of the 12 bits declared needed; PSNR" "$W/p16.stats"; then
    ok "compress: data range and bits needed reported, no warning for --bits 12"
else
    bad "compress --bits 12: $(cat "$W/err") / $(grep data "$W/p16.stats")"
fi

# Quantization profiles (docs/ACCURACY.md "Quantization profiles"): --profile mse is an ordinary
# file with flat steps (Table I's DC step, 16 s, on every plane), the same bytes on one thread and
# two and as --steps flat --dead-zone 0.2; --check passes and the reference decoder (below) reads it.
run "compress --profile mse" "$P-compress" "$W/p16.raw" "$W/mse.dcv" --dims $D --type u16 --bits 12 --scale 2 \
    --profile mse --threads 1
if grep -q "quantization: flat steps, dead zone 0.199 of a step" "$W/out"; then ok "compress --profile mse: reported"
else bad "compress --profile mse: no quantization line"; fi
run "compress --profile mse, 2 threads" "$P-compress" "$W/p16.raw" "$W/mse2.dcv" --dims $D --type u16 --bits 12 \
    --scale 2 --profile mse --threads 2
run "compress --steps flat --dead-zone 0.2" "$P-compress" "$W/p16.raw" "$W/mse3.dcv" --dims $D --type u16 --bits 12 \
    --scale 2 --dead-zone 0.2 --steps flat
if cmp -s "$W/mse.dcv" "$W/mse2.dcv" && cmp -s "$W/mse.dcv" "$W/mse3.dcv"; then ok "--profile mse: same bytes on 1 and 2 threads and spelled out"
else bad "--profile mse: files differ"; fi
run "info --check on an mse file" "$P-info" "$W/mse.dcv" --check
if grep -Eq "^steps .*: (32 ){21}32$" "$W/out"; then ok "mse file: step 32 (16 s) on every plane"
else bad "mse file: steps $(grep '^steps' "$W/out")"; fi
must_fail "compress --dead-zone 0.6" compress "--dead-zone" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims $D --type u16 --bits 12 --dead-zone 0.6
must_fail "compress --profile fast" compress "--profile" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims $D --type u16 --bits 12 --profile fast
# Format 2 (docs/FORMAT.md section 3: every voxel coded once): the same bytes on one and two
# threads, read by dctvol-info --check, dctvol-decompress (also --reduce and --lossless), dctvol-slice
# and the reference decoder (below); smaller than format 1 at the same scale, about the same SNR;
# dctvol-render draws it as the volume it decodes to.
run "compress --format 2" "$P-compress" "$W/p16.raw" "$W/f2.dcv" --dims $D --type u16 --bits 12 --scale 0.5 --threads 1 \
    --format 2
run "compress --format 2, 2 threads" "$P-compress" "$W/p16.raw" "$W/f2b.dcv" --dims $D --type u16 --bits 12 --scale 0.5 \
    --threads 2 --format 2
if cmp -s "$W/f2.dcv" "$W/f2b.dcv"; then ok "--format 2: same bytes on 1 and 2 threads"; else bad "--format 2: files differ"; fi
run "info --check on a format 2 file" "$P-info" "$W/f2.dcv" --check
if grep -q "format 2\.0" "$W/out" && grep -q "70 x 50 x 40 voxels" "$W/out"; then ok "info: format 2.0"
else bad "info on format 2: $(head -n 1 "$W/out")"; fi
run "decompress format 2" "$P-decompress" "$W/f2.dcv" "$W/f2.out"
run "compare format 2" "$P-compare-raw" "$W/p16.raw" "$W/f2.out" --dims $D --type u16 --bits 12 --min-snr 38
f1snr=$("$P-compare-raw" "$W/p16.raw" "$W/p16.out" --dims $D --type u16 --bits 12 | sed -n 's/.*snr_db \([0-9.]*\).*/\1/p')
f2snr=$(sed -n 's/.*snr_db \([0-9.]*\).*/\1/p' "$W/out")
s1=$(wc -c <"$W/p16.dcv") s2=$(wc -c <"$W/f2.dcv")
if awk -v a="$f1snr" -v b="$f2snr" -v s1="$s1" -v s2="$s2" 'BEGIN { exit !(s2 < 0.9 * s1 && b > a - 0.5) }'; then
    ok "format 2: $s2 bytes against format 1's $s1 at s = 0.5, SNR $f2snr against $f1snr dB"
else bad "format 2: $s2 bytes / $f2snr dB against $s1 / $f1snr"; fi
run "decompress --reduce 2, format 2" "$P-decompress" "$W/f2.dcv" "$W/f2r.out" --reduce 2
if [ "$(wc -c <"$W/f2r.out")" -eq $((2 * 35 * 25 * 20)) ]; then ok "format 2 --reduce 2: size"; else bad "format 2 --reduce 2: size"; fi
for ax in x y z; do
    run "slice format 2 axis $ax" "$P-slice" "$W/f2.dcv" "$W/f2s.png" --axis $ax --index 33
done
run "compress --format 2 --lossless" "$P-compress" "$W/p16.raw" "$W/f2l.dcv" --dims $D --type u16 --bits 12 --format 2 \
    --lossless
run "decompress format 2.2" "$P-decompress" "$W/f2l.dcv" "$W/f2l.out"
if cmp -s "$W/p16.raw" "$W/f2l.out" && "$P-info" "$W/f2l.dcv" | grep -q "format 2\.2"; then ok "format 2.2 --lossless: exact"
else bad "format 2.2 --lossless: not exact"; fi
must_fail "compress --format 3" compress "--format" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims $D --type u16 --bits 12 --format 3
if [ -x "$P-render" ]; then
    # rendered as the volume it decodes to: the same picture as the decompressed raw file's,
    # on one thread and two (the decoded macro-blocks behind a lock)
    for th in 1 2; do
        run "render format 2, $th threads" "$P-render" "$W/f2.dcv" "$W/f2a.png" --size 96x80 --view 30,20 \
            --fit volume --preset ct-bone --threads $th
        run "render its decompressed volume" "$P-render" "$W/f2.out" "$W/f2b.png" --dims $D --type u16 --bits 12 \
            --size 96x80 --view 30,20 --fit volume --preset ct-bone --threads $th
        if cmp -s "$W/f2a.png" "$W/f2b.png"; then ok "format 2 render = the decoded volume's, $th threads"
        else bad "format 2 render differs from the decoded volume's ($th threads)"; fi
    done
fi
run "compress u16 declared 16 bits" "$P-compress" "$W/p16.raw" "$W/p16w.dcv" --dims $D --type u16 --scale 0.5
if [ "$(wc -l <"$W/err")" -eq 1 ] && grep -q "warning: the data (0\.\.4095) needs 12 bits of the 16 declared: steps for 16 bits are 16x" "$W/err" &&
    grep -q "data 0\.\.4095, 12 of the 16 bits declared needed" "$W/out"; then
    ok "compress: warning when the data needs 4 fewer bits than declared"
else
    bad "compress declared 16 bits: $(cat "$W/err")"
fi
# PSNR against the data's range, computed here from the printed MSE terms: 10 log10(4095^2 / mse)
# must lie below the declared-peak PSNR by 20 log10(65535 / 4095) = 24.08 dB
if awk -v a="$(field "$W/out" PSNR)" -v b="$(awk '/against the data/ { for (i = 1; i <= NF; i++) if ($i == "PSNR") print $(i + 1) }' "$W/out")" \
    'BEGIN { d = a - b - 24.08; exit !(d < 0.01 && d > -0.01) }'; then
    ok "compress: PSNR against the data's range = declared PSNR - 20 log10(65535 / 4095)"
else
    bad "compress: PSNR against the data's range ($(grep against "$W/out"))"
fi
run "compress u16 declared 16 bits, --qbits 16: no warning" "$P-compress" "$W/p16.raw" "$W/p16w.dcv" --dims $D --type u16 --qbits 16 --scale 0.5
if [ ! -s "$W/err" ]; then ok "compress: no warning with --qbits given"; else bad "compress --qbits: $(cat "$W/err")"; fi
if [ "$(wc -c <"$W/p16.out")" -eq $((2 * N)) ]; then ok "decompress size"; else bad "decompress size"; fi
run "compare u16: max error <= 120, SNR >= 38 dB" \
    "$P-compare-raw" "$W/p16.raw" "$W/p16.out" --dims $D --type u16 --bits 12 --max-err 120 --min-snr 38
# The encoder's own measurements must be those of an independent decode.
if [ "$(field "$W/out" max_abs_diff)" = "$(field "$W/p16.stats" "max error")" ]; then
    ok "compress stats: max error matches decompress"
else
    bad "compress stats: max error $(field "$W/p16.stats" "max error") vs $(field "$W/out" max_abs_diff)"
fi
if awk -v a="$(field "$W/out" snr_db)" -v b="$(field "$W/p16.stats" SNR)" \
    'BEGIN { d = a - b; exit !(d < 0.01 && d > -0.01) }'; then
    ok "compress stats: SNR matches decompress"
else
    bad "compress stats: SNR"
fi

# The demo's volume and scale (make demo): a double-precision IDCT gives SNR
# 38.4 dB and max error 199 here.
run "round trip 128x128x96 u16/12 s=1 (the demo)" sh -c "'$P-phantom-raw' '$W/t.raw' --dims 128x128x96 &&
    '$P-compress' '$W/t.raw' '$W/t.dcv' --dims 128x128x96 --type u16 --bits 12 --quiet &&
    '$P-decompress' '$W/t.dcv' '$W/t.out' &&
    '$P-compare-raw' '$W/t.raw' '$W/t.out' --dims 128x128x96 --type u16 --bits 12 --max-err 250 --min-snr 37"

# Bit depths below 8 are left out: a voxel of such data is either right or
# off by a large part of its range, so the phantom's sharp edges stay lossy
# (1-bit at s = 1: SNR 3 dB).
for spec in "u8 8 33x17x9" "u8 8 5x3x70" "i16 12 45x37x33" "i16 16 16x16x40" "u16 16 8x8x8" \
    "u8 6 1x1x1" "u16 12 1x40x1"; do
    read -r ty bi di <<<"$spec"
    run "round trip $ty/$bi $di" sh -c "'$P-phantom-raw' '$W/t.raw' --dims $di --type $ty --bits $bi &&
        '$P-compress' '$W/t.raw' '$W/t.dcv' --dims $di --type $ty --bits $bi --scale 0.25 --quiet &&
        '$P-decompress' '$W/t.dcv' '$W/t.out' &&
        '$P-compare-raw' '$W/t.raw' '$W/t.out' --dims $di --type $ty --bits $bi --min-snr 18"
done

# dctvol-decompress --threads N: the same bytes for every N (files and
# standard output, the three types, a grid wider than the gathering buffer's
# run is not needed: the runs are what the workers split)
for spec in "u16 12 131x70x66" "u8 8 95x33x40" "i16 16 40x97x35"; do
    read -r ty bi di <<<"$spec"
    "$P-phantom-raw" "$W/th.raw" --dims $di --type $ty --bits $bi
    "$P-compress" "$W/th.raw" "$W/th.dcv" --dims $di --type $ty --bits $bi --quiet
    "$P-decompress" "$W/th.dcv" "$W/th1.out" --threads 1
    for n in 2 3 7; do
        run "decompress --threads $n = --threads 1 ($ty $di)" sh -c "'$P-decompress' '$W/th.dcv' '$W/thn.out' --threads $n &&
            cmp '$W/th1.out' '$W/thn.out'"
    done
    run "decompress --threads 2 to stdout ($ty $di)" sh -c "'$P-decompress' '$W/th.dcv' - --threads 2 | cmp - '$W/th1.out'"
    run "decompress --threads 2 from stdin ($ty $di)" sh -c "'$P-decompress' - '$W/thn.out' --threads 2 <'$W/th.dcv' &&
        cmp '$W/th1.out' '$W/thn.out'"
done
# dctvol-decompress --reduce N: ceil(dims / N) voxels; the same bytes to a
# file, to standard output and from standard input; --reduce 1 is the full
# volume; and each level close to the N^3 box average of the full decode,
# computed here by awk from the full-resolution output alone (a check
# independent of the library's level code, which tests/test_level.c checks
# against double precision): PSNR above the plain subsampling's (the voxel
# under each cell centre), which the low-pass must beat on this phantom.
"$P-phantom-raw" "$W/rd.raw" --dims 45x38x33 --type u16 --bits 12
"$P-compress" "$W/rd.raw" "$W/rd.dcv" --dims 45x38x33 --type u16 --bits 12 --quiet
"$P-decompress" "$W/rd.dcv" "$W/rd.full" >/dev/null
run "decompress --reduce 1 = the full volume" sh -c "'$P-decompress' '$W/rd.dcv' '$W/rd1.out' --reduce 1 && cmp '$W/rd1.out' '$W/rd.full'"
for n in 2 4 8; do
    "$P-decompress" "$W/rd.dcv" "$W/rd$n.out" --reduce $n >/dev/null
    cx=$(((45 + n - 1) / n)) cy=$(((38 + n - 1) / n)) cz=$(((33 + n - 1) / n))
    if [ "$(wc -c <"$W/rd$n.out")" -eq $((2 * cx * cy * cz)) ]; then ok "decompress --reduce $n: ${cx}x${cy}x${cz}"; else bad "decompress --reduce $n size"; fi
    run "decompress --reduce $n to stdout" sh -c "'$P-decompress' '$W/rd.dcv' - --reduce $n | cmp - '$W/rd$n.out'"
    run "decompress --reduce $n from stdin" sh -c "'$P-decompress' - '$W/rdn.out' --reduce $n <'$W/rd.dcv' && cmp '$W/rdn.out' '$W/rd$n.out'"
    od -An -v -tu2 "$W/rd.full" >"$W/rd.full.txt"
    od -An -v -tu2 "$W/rd$n.out" >"$W/rdn.txt"
    psnr=$(awk -v X=45 -v Y=38 -v Z=33 -v n=$n -v cx=$cx -v cy=$cy -v cz=$cz '
        NR == FNR { for (i = 1; i <= NF; i++) full[k++] = $i; next }
        { for (i = 1; i <= NF; i++) red[m++] = $i }
        END {
            for (z = 0; z < cz; z++) for (y = 0; y < cy; y++) for (x = 0; x < cx; x++) {
                s = 0; c = 0
                for (l = 0; l < n; l++) for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
                    px = n * x + i; py = n * y + j; pz = n * z + l
                    if (px < X && py < Y && pz < Z) { s += full[(pz * Y + py) * X + px]; c++ }
                }
                b = s / c
                qx = n * x + n / 2 - 1; qy = n * y + n / 2 - 1; qz = n * z + n / 2 - 1
                if (qx >= X) qx = X - 1; if (qy >= Y) qy = Y - 1; if (qz >= Z) qz = Z - 1
                d = red[(z * cy + y) * cx + x] - b; e += d * d
                d = full[(qz * Y + qy) * X + qx] - b; f += d * d
            }
            N = cx * cy * cz
            printf "%.1f %.1f\n", 10 * log(4095 * 4095 / (e / N)) / log(10), 10 * log(4095 * 4095 / (f / N)) / log(10)
        }' "$W/rd.full.txt" "$W/rdn.txt")
    read -r pl ps <<<"$psnr"
    if ge "$pl" "$ps" && ge "$pl" 24; then ok "decompress --reduce $n: $pl dB against the box average (subsampling $ps dB)"
    else bad "decompress --reduce $n: $pl dB against the box average (subsampling $ps dB)"; fi
done
must_fail "decompress --reduce 3" decompress "--reduce" "$W/e.raw" "$P-decompress" "$W/rd.dcv" "$W/e.raw" --reduce 3
must_fail "decompress --reduce 16" decompress "--reduce" "$W/e.raw" "$P-decompress" "$W/rd.dcv" "$W/e.raw" --reduce 16
# dctvol-slice --reduce N: an image N times smaller, the plane of the cell
# holding the index (native pixels: the size is exact)
for n in 2 4 8; do
    run "slice --reduce $n" "$P-slice" "$W/rd.dcv" "$W/rds$n.png" --axis z --index 17 --reduce $n --native-pixels
    if [ "$(od -An -j16 -N8 -tu1 "$W/rds$n.png" | awk '{ print $3 * 256 + $4 "x" $7 * 256 + $8 }')" = "$(((45 + n - 1) / n))x$(((38 + n - 1) / n))" ]; then
        ok "slice --reduce $n: size"; else bad "slice --reduce $n: size"; fi
done
must_fail "slice --reduce 0" slice "--reduce" "$W/e.png" "$P-slice" "$W/rd.dcv" "$W/e.png" --axis z --index 1 --reduce 0
must_fail "decompress --threads 0" decompress "--threads" "$W/e.raw" "$P-decompress" "$W/th.dcv" "$W/e.raw" --threads 0
must_fail "decompress: unknown option" decompress "--bogus" "$W/e.raw" "$P-decompress" "$W/th.dcv" "$W/e.raw" --bogus

# Steps for the depth (--qbits): by default s x Table I x 2^(bits - 12); --qbits 12
# keeps Table I's absolute steps, coarser on 8-bit data, so a smaller file.
"$P-phantom-raw" "$W/q8.raw" --dims 40x40x40 --type u8 --bits 8
run "compress u8 default steps" sh -c "'$P-compress' '$W/q8.raw' '$W/q8.dcv' --dims 40x40x40 --type u8 >'$W/q8.txt'"
run "compress u8 --qbits 12" sh -c "'$P-compress' '$W/q8.raw' '$W/q12.dcv' --dims 40x40x40 --type u8 --qbits 12 >'$W/q12.txt'"
if grep -q "(steps for 8 bits)" "$W/q8.txt" && grep -q "(steps for 12 bits)" "$W/q12.txt"; then
    ok "compress reports the steps' depth"
else
    bad "compress reports the steps' depth"
fi
if [ "$(wc -c <"$W/q12.dcv")" -lt "$(wc -c <"$W/q8.dcv")" ] &&
    ge "$(field "$W/q8.txt" SNR)" "$(awk -v a="$(field "$W/q12.txt" SNR)" 'BEGIN { print a + 8 }')"; then
    ok "--qbits 12 on u8: smaller file, SNR 8+ dB lower"
else
    bad "--qbits 12 on u8: smaller file, SNR 8+ dB lower"
fi
must_fail "--qbits 3 on u8" compress "qbits" "$W/bad.dcv" "$P-compress" "$W/q8.raw" "$W/bad.dcv" \
    --dims 40x40x40 --type u8 --qbits 3
must_fail "--qbits 17" compress "qbits" "$W/bad.dcv" "$P-compress" "$W/q8.raw" "$W/bad.dcv" \
    --dims 40x40x40 --type u8 --qbits 17

# ---- dctvol-phantom: the phantom compressed without a raw file ----------------
# It must write the very file that phantom-raw + compress write.
for spec in "u16 12 45x37x33 1" "i16 16 33x17x70 0.5" "u8 8 64x1x9 2"; do
    read -r ty bi di sc <<<"$spec"
    run "phantom $ty/$bi $di s=$sc = phantom-raw + compress" sh -c "'$P-phantom' '$W/ph.dcv' --dims $di --type $ty --bits $bi --scale $sc --quiet &&
        '$P-phantom-raw' '$W/ph.raw' --dims $di --type $ty --bits $bi &&
        '$P-compress' '$W/ph.raw' '$W/ph2.dcv' --dims $di --type $ty --bits $bi --scale $sc --quiet &&
        cmp '$W/ph.dcv' '$W/ph2.dcv'"
done
# The CT-like phantom likewise (default noise, and another noise and seed).
for spec in "u16 12 45x37x33 1 " "i16 12 33x40x35 2 --noise 100 --seed 9"; do
    read -r ty bi di sc ex <<<"$spec"
    run "phantom --kind ct $ty/$bi $di $ex = phantom-raw + compress" sh -c "'$P-phantom' '$W/ph.dcv' --kind ct --dims $di --type $ty --bits $bi --scale $sc $ex --quiet &&
        '$P-phantom-raw' '$W/ph.raw' --kind ct --dims $di --type $ty --bits $bi $ex &&
        '$P-compress' '$W/ph.raw' '$W/ph2.dcv' --dims $di --type $ty --bits $bi --scale $sc --quiet &&
        cmp '$W/ph.dcv' '$W/ph2.dcv'"
done
run "phantom-raw --kind ct is not --kind shepp" sh -c "'$P-phantom-raw' '$W/ct.raw' --kind ct --dims 20x20x20 &&
    '$P-phantom-raw' '$W/sh.raw' --kind shepp --dims 20x20x20 && '$P-phantom-raw' '$W/df.raw' --dims 20x20x20 &&
    cmp -s '$W/sh.raw' '$W/df.raw' && ! cmp -s '$W/ct.raw' '$W/sh.raw'"
must_fail "phantom --kind mri" phantom "kind" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv" --dims 8x8x8 --kind mri
must_fail "phantom --seed without --kind ct" phantom "kind ct" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv" --dims 8x8x8 --seed 3
must_fail "phantom --noise 4096" phantom "noise" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv" --dims 8x8x8 --kind ct --noise 4096
must_fail "phantom without --dims" phantom "dims" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv"
must_fail "phantom --bits 9 for u8" phantom "bits" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv" --dims 8x8x8 --type u8 --bits 9
must_fail "phantom into a missing directory" phantom "." "$W/nodir/x.dcv" "$P-phantom" "$W/nodir/x.dcv" --dims 8x8x8

# ---- NRRD input -------------------------------------------------------------
"$P-compress" "$W/p16.raw" "$W/ref.dcv" --dims $D --type u16 --bits 12 --spacing 1,1,2.5 --quiet
nrrd_head() { # encoding endian [extra line]
    printf 'NRRD0004\n# made by test_tools.sh\ntype: unsigned short\ndimension: 3\n'
    printf 'sizes: 70 50 40\nspacings: 1 1 2.5\nencoding: %s\nendian: %s\n' "$1" "$2"
    if [ $# -gt 2 ]; then printf '%s\n' "$3"; fi
}
{ nrrd_head raw little; echo; cat "$W/p16.raw"; } >"$W/a.nrrd"
run "NRRD raw attached" "$P-compress" "$W/a.nrrd" "$W/a.dcv" --bits 12 --quiet
run "NRRD raw attached = raw input" cmp "$W/a.dcv" "$W/ref.dcv"
{ nrrd_head gzip little; echo; gzip -c "$W/p16.raw"; } >"$W/g.nrrd"
run "NRRD gzip attached" "$P-compress" "$W/g.nrrd" "$W/g.dcv" --bits 12 --quiet
run "NRRD gzip = raw input" cmp "$W/g.dcv" "$W/ref.dcv"
dd if="$W/p16.raw" of="$W/p16be.raw" conv=swab 2>/dev/null
gzip -c "$W/p16be.raw" >"$W/p16be.raw.gz"
nrrd_head gz big "data file: p16be.raw.gz" >"$W/d.nhdr"
run "NRRD detached gzip big-endian" "$P-compress" "$W/d.nhdr" "$W/d.dcv" --bits 12 --quiet
run "NRRD detached = raw input" cmp "$W/d.dcv" "$W/ref.dcv"
{ nrrd_head raw big; echo; cat "$W/p16be.raw"; } >"$W/b.nrrd"
run "NRRD raw big-endian = raw input" sh -c "'$P-compress' '$W/b.nrrd' '$W/b.dcv' --bits 12 --quiet && cmp '$W/b.dcv' '$W/ref.dcv'"
"$P-phantom-raw" "$W/p8.raw" --dims 33x17x9 --type u8
"$P-compress" "$W/p8.raw" "$W/p8ref.dcv" --dims 33x17x9 --type u8 --spacing 0.5,0.5,2 --quiet
{ printf 'NRRD0005\r\ntype: uchar\r\ndimension: 3\r\nspace: left-posterior-superior\r\n'
  printf 'sizes: 33 17 9\r\nspace directions: (0.5,0,0) (0,-0.5,0) (0,0,2)\r\n'
  printf 'kinds: domain domain domain\r\nkey:=value\r\nencoding: raw\r\n\r\n'; cat "$W/p8.raw"; } >"$W/u8.nrrd"
# the NRRD's frame goes into a geometry block (format 1.1): the coded data is the raw input's, and
# dctvol-info shows the space and the mirrored y axis (the sign of a space direction is kept)
run "NRRD uchar, CRLF, space directions" sh -c "'$P-compress' '$W/u8.nrrd' '$W/u8.dcv' --quiet &&
    '$P-decompress' '$W/u8.dcv' '$W/u8a.raw' >/dev/null && '$P-decompress' '$W/p8ref.dcv' '$W/u8b.raw' >/dev/null &&
    cmp '$W/u8a.raw' '$W/u8b.raw' && [ \$(wc -c <'$W/u8.dcv') -eq \$((\$(wc -c <'$W/p8ref.dcv') + 160)) ]"
"$P-info" "$W/u8.dcv" >"$W/u8.info" 2>&1 || true
if grep -q "format 1.1" "$W/u8.info" && grep -q "geometry   space LPS, origin (0, 0, 0)" "$W/u8.info" &&
    grep -q "y axis (0, -1, 0)" "$W/u8.info" && grep -q "spacing    0.5, 0.5, 2" "$W/u8.info"; then
    ok "NRRD space directions: spacing 0.5,0.5,2, LPS, the y axis mirrored (dctvol-info)"
else
    bad "NRRD space directions: $(cat "$W/u8.info")"
fi
# the options: a frame, a rescale to HU and its unit; a bad frame and a bad unit are refused
run "compress --space --origin --direction --rescale --unit" "$P-compress" "$W/p8.raw" "$W/geo.dcv" --dims 33x17x9 --type u8 \
    --space RAS --origin -10.5,20,1e-3 --direction 0,1,0,-1,0,0,0,0,1 --rescale 2,-1024 --unit HU --quiet
"$P-info" "$W/geo.dcv" >"$W/g.info" 2>&1 || true
if grep -q "geometry   space RAS, origin (-10.5, 20, 0.001)" "$W/g.info" && grep -q "x axis (0, 1, 0)" "$W/g.info" &&
    grep -q "y axis (-1, 0, 0)" "$W/g.info" && grep -q "values     stored v means 2 v + -1024 HU" "$W/g.info"; then
    ok "dctvol-info shows the geometry given to dctvol-compress"
else
    bad "geometry options: $(cat "$W/g.info")"
fi
must_fail "compress --direction degenerate" compress "--direction" "$W/e.dcv" "$P-compress" "$W/p8.raw" "$W/e.dcv" \
    --dims 33x17x9 --type u8 --direction 1,0,0,1,0,0,0,0,1
must_fail "compress --direction not unit" compress "length 2" "$W/e.dcv" "$P-compress" "$W/p8.raw" "$W/e.dcv" \
    --dims 33x17x9 --type u8 --direction 2,0,0,0,1,0,0,0,1
must_fail "compress --unit too long" compress "--unit" "$W/e.dcv" "$P-compress" "$W/p8.raw" "$W/e.dcv" \
    --dims 33x17x9 --type u8 --unit 0123456789abcdef
must_fail "compress --rescale slope 0" compress "--rescale" "$W/e.dcv" "$P-compress" "$W/p8.raw" "$W/e.dcv" \
    --dims 33x17x9 --type u8 --rescale 0,1
# ---- NIfTI and MetaImage (examples/readers/): headers written here with perl's pack, the voxels
# of p16.raw (70x50x40 u16); each file's voxels must be the raw input's, its frame what dctvol-info shows
"$P-compress" "$W/p16.raw" "$W/r16.dcv" --dims $D --type u16 --bits 12 --quiet
"$P-decompress" "$W/r16.dcv" "$W/r16.out" >/dev/null
# nifti1 ENDIAN(< or >) MAGIC VOX_OFFSET QFORM SFORM QUATERN(b,c,d) QOFFSET(x,y,z) PIXDIM0: a NIfTI-1 header
nifti1() {
    perl -e 'my ($e, $m, $vo, $qf, $sf, @r) = @ARGV;
        my $f = "l$e a10 a18 l$e s$e c c s$e" . "8 f$e" . "3 s$e s$e s$e s$e f$e" . "8 f$e f$e f$e s$e c c f$e f$e f$e f$e l$e l$e a80 a24 s$e s$e f$e" . "6 f$e" . "4 f$e" . "4 f$e" . "4 a16 a4";
        print pack($f, 348, "", "", 0, 0, 0, 0, 3, 70, 50, 40, 1, 1, 1, 1, 0, 0, 0, 0, 512, 16, 0,
            $r[6], 0.8, 0.9, 2.5, 0, 0, 0, 0, $vo, 1, -1024, 0, 0, 2, 0, 0, 0, 0, 0, 0, "", "", $qf, $sf,
            @r[0 .. 5], -0.8, 0, 0, 100, 0, 0.9, 0, -50, 0, 0, 2.5, 20, "", $m);
        print "\0\0\0\0" if $vo == 352;' -- "$@"
}
{ nifti1 '<' "n+1" 352 0 1 0 0 0 0 0 0 1; cat "$W/p16.raw"; } >"$W/n1.nii"
gzip -c "$W/n1.nii" >"$W/n1.nii.gz"
dd if="$W/p16.raw" of="$W/p16be.raw" conv=swab status=none
{ nifti1 '>' "n+1" 352 0 1 0 0 0 0 0 0 1; cat "$W/p16be.raw"; } >"$W/n1be.nii"
nifti1 '<' "ni1" 0 0 1 0 0 0 0 0 0 1 >"$W/pair.hdr"
cp "$W/p16.raw" "$W/pair.img"
# qform only: 90 degrees about z (d = sin 45), qfac -1 (z mirrored), offset (1,2,3)
{ nifti1 '<' "n+1" 352 1 0 0 0 0.70710678 1 2 3 -1; cat "$W/p16.raw"; } >"$W/q1.nii"
# NIfTI-2, sform as above
{ perl -e 'my $f = "l< a8 s< s< q<8 d<3 d<8 q< d< d< d< d< d< d< q< q< a80 a24 l< l< d<6 d<4 d<4 d<4 l< l< l< a16 c a15";
    print pack($f, 540, "n+2\0\r\n\032\n", 512, 16, 3, 70, 50, 40, 1, 1, 1, 1, 0, 0, 0, 1, 0.8, 0.9, 2.5, 0, 0, 0, 0,
        544, 1, -1024, 0, 0, 0, 0, 0, 0, "", "", 0, 1, 0, 0, 0, 0, 0, 0, -0.8, 0, 0, 100, 0, 0.9, 0, -50, 0, 0, 2.5, 20,
        0, 2, 0, "", 0, ""), "\0\0\0\0";'; cat "$W/p16.raw"; } >"$W/n2.nii"
{ printf 'ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n'
  printf 'TransformMatrix = 1 0 0 0 -1 0 0 0 1\nOffset = -10 20 30.5\nElementSpacing = 0.5 0.5 1.25\n'
  printf 'DimSize = 70 50 40\nElementType = MET_USHORT\nElementDataFile = LOCAL\n'; cat "$W/p16.raw"; } >"$W/m.mha"
{ printf 'ObjectType = Image\nNDims = 3\nDimSize = 70 50 40\nElementType = MET_USHORT\nElementSpacing = 1 1 2\n'
  printf 'ElementDataFile = p16.raw\n'; } >"$W/m.mhd"
# near FILE KEY VALUES...: the numbers after KEY on FILE's line are VALUES within 1e-5
near() {
    local f=$1 key=$2
    shift 2
    awk -v key="$key" -v want="$*" 'index($0, key) {
        s = substr($0, index($0, key) + length(key)); gsub(/[(),]/, " ", s); n = split(s, got, " "); m = split(want, w, " ")
        for (i = 1; i <= m; i++) if (!(got[i] - w[i] < 1e-5 && w[i] - got[i] < 1e-5)) exit 1
        found = 1 } END { exit !found }' "$f"
}
for case in "n1.nii:NIfTI-1" "n1.nii.gz:NIfTI-1 gzip" "n1be.nii:NIfTI-1 big-endian" "pair.hdr:NIfTI-1 .hdr/.img" \
    "q1.nii:NIfTI-1 qform" "n2.nii:NIfTI-2" "m.mha:MetaImage .mha" "m.mhd:MetaImage .mhd"; do
    f=${case%%:*} name=${case#*:}
    rm -f "$W/x.dcv" "$W/x.out"
    if "$P-compress" "$W/$f" "$W/x.dcv" --bits 12 --quiet 2>"$W/err" && "$P-decompress" "$W/x.dcv" "$W/x.out" >/dev/null &&
        cmp -s "$W/x.out" "$W/r16.out" && "$P-info" "$W/x.dcv" >"$W/x.info"; then
        ok "$name: the voxels of the raw input"
    else
        bad "$name: $(cat "$W/err")"
        continue
    fi
    case $f in
    n1.nii | n1.nii.gz | n1be.nii | pair.hdr | n2.nii)
        if near "$W/x.info" "spacing" 0.8 0.9 2.5 && near "$W/x.info" "space RAS, origin" 100 -50 20 &&
            near "$W/x.info" "x axis" -1 0 0 && near "$W/x.info" "z axis" 0 0 1 &&
            grep -q "stored v means 1 v + -1024$" "$W/x.info"; then
            ok "$name: sform frame (RAS, x mirrored, origin 100,-50,20), spacing, rescale"
        else
            bad "$name frame: $(cat "$W/x.info")"
        fi ;;
    q1.nii)
        if near "$W/x.info" "space RAS, origin" 1 2 3 && near "$W/x.info" "x axis" 0 1 0 &&
            near "$W/x.info" "y axis" -1 0 0 && near "$W/x.info" "z axis" 0 0 -1 && near "$W/x.info" "spacing" 0.8 0.9 2.5; then
            ok "$name: the quaternion's rotation (x -> +y, y -> -x) and qfac -1 (z -> -z)"
        else
            bad "$name frame: $(cat "$W/x.info")"
        fi ;;
    m.mha)
        if near "$W/x.info" "space LPS, origin" -10 20 30.5 && near "$W/x.info" "y axis" 0 -1 0 &&
            near "$W/x.info" "spacing" 0.5 0.5 1.25; then
            ok "$name: LPS frame, TransformMatrix, Offset, ElementSpacing"
        else
            bad "$name frame: $(cat "$W/x.info")"
        fi ;;
    m.mhd)
        if near "$W/x.info" "spacing" 1 1 2 && grep -q "format 1.0" "$W/x.info"; then
            ok "$name: no frame given, no geometry block (format 1.0), spacing 1,1,2"
        else
            bad "$name: $(cat "$W/x.info")"
        fi ;;
    esac
done
# refused, with a message that says why; an input that is no format names the formats read
{ nifti1 '<' "n+1" 352 0 1 0 0 0 0 0 0 1 | perl -pe 'BEGIN { $/ = \348 } substr($_, 70, 2) = pack("s<", 16) if $. == 1'; cat "$W/p16.raw"; } >"$W/f32.nii"
must_fail "NIfTI float32 refused" compress "datatype 16" "$W/e.dcv" "$P-compress" "$W/f32.nii" "$W/e.dcv"
head -c 300 "$W/n1.nii" >"$W/cut.nii"
must_fail "NIfTI cut short" compress "cut short" "$W/e.dcv" "$P-compress" "$W/cut.nii" "$W/e.dcv"
sed 's/CompressedData = False/CompressedData = True/' "$W/m.mha" >"$W/z.mha"
must_fail "MetaImage compressed refused" compress "compressed MetaImage" "$W/e.dcv" "$P-compress" "$W/z.mha" "$W/e.dcv"
must_fail "unknown format names the formats read" compress "NIfTI-1 and NIfTI-2 .*MetaImage" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv"
"$P-phantom-raw" "$W/pi.raw" --dims 33x17x9 --type i16 --bits 12
"$P-compress" "$W/pi.raw" "$W/piref.dcv" --dims 33x17x9 --type i16 --bits 12 --quiet
{ printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 33 17 9\nendian: little\nencoding: gz\n\n'
  gzip -c "$W/pi.raw"; } >"$W/i16.dat"
run "NRRD short gzip, found by its magic" sh -c "'$P-compress' '$W/i16.dat' '$W/i16.dcv' --bits 12 --quiet && cmp '$W/i16.dcv' '$W/piref.dcv'"
run "info shows the NRRD spacing" sh -c "'$P-info' '$W/g.dcv' --summary | grep -q 'spacing *1, 1, 2.5'"

# ---- target SNR ---------------------------------------------------------------
for target in 30 45; do
    run "--target-snr $target" "$P-compress" "$W/p16.raw" "$W/snr.dcv" --dims $D --type u16 --bits 12 --target-snr $target
    got=$(field "$W/out" SNR)
    if ge "$got" $target; then ok "--target-snr $target reached ($got dB)"; else bad "--target-snr $target: got $got dB"; fi
    "$P-decompress" "$W/snr.dcv" "$W/snr.out"
    run "--target-snr $target: decoded SNR" "$P-compare-raw" "$W/p16.raw" "$W/snr.out" --dims $D --type u16 --bits 12 --min-snr $target
done
"$P-compress" "$W/p16.raw" "$W/snr.dcv" --dims $D --type u16 --bits 12 --target-snr 30 >"$W/snr.stats"
s30=$(field "$W/snr.stats" "s =")
run "--target-snr 30 picks s > 1" ge "$s30" 1.0001

# ---- lossless and error-bounded files (format 1.2, the residual layer) --------
# Checked against the input itself (cmp; dctvol-compare-raw's max error).
for c in "u8 8 37x29x33" "u16 12 45x38x33" "i16 16 33x17x40" "u16 16 61x9x31"; do
    set -- $c
    "$P-phantom-raw" "$W/ll.raw" --dims $3 --type $1 --bits $2 --kind ct
    run "--lossless $1/$2 $3: exact" sh -c "'$P-compress' '$W/ll.raw' '$W/ll-$1-$2.dcv' --dims $3 --type $1 --bits $2 --lossless --quiet &&
        '$P-decompress' '$W/ll-$1-$2.dcv' '$W/ll.out' && cmp '$W/ll.raw' '$W/ll.out'"
    for e in 1 5; do
        run "--max-error $e $1/$2 $3: within $e" sh -c "'$P-compress' '$W/ll.raw' '$W/me-$1-$2-$e.dcv' --dims $3 --type $1 --bits $2 --max-error $e --quiet &&
            '$P-decompress' '$W/me-$1-$2-$e.dcv' '$W/me.out' &&
            '$P-compare-raw' '$W/ll.raw' '$W/me.out' --dims $3 --type $1 --bits $2 --max-err $e"
    done
done
run "--lossless: decompress on one thread and on three, the same exact volume" sh -c "'$P-decompress' '$W/ll-u16-12.dcv' '$W/ll1.out' --threads 1 &&
    '$P-decompress' '$W/ll-u16-12.dcv' '$W/ll3.out' --threads 3 && cmp '$W/ll1.out' '$W/ll3.out'"
run "info names the residual layer" sh -c "'$P-info' '$W/ll-u16-12.dcv' --summary | grep -q '^residual   lossless'"
run "info --check decodes the residual layer" "$P-info" "$W/ll-u16-12.dcv" --summary --check
run "--lossy: the lossy layer of a lossless file" sh -c "'$P-decompress' '$W/ll-u16-12.dcv' '$W/ll.out' --lossy &&
    ! cmp -s '$W/ll.raw' '$W/ll.out'"
"$P-phantom-raw" "$W/ll.raw" --dims 45x38x33 --type u16 --bits 12 --kind ct
run "--target-snr 200 (past the lossy layer): a lossless file" sh -c "'$P-compress' '$W/ll.raw' '$W/t200.dcv' --dims 45x38x33 --type u16 --bits 12 --target-snr 200 --quiet &&
    '$P-decompress' '$W/t200.dcv' '$W/ll.out' && cmp '$W/ll.raw' '$W/ll.out'"
must_fail "--lossless from a stream" decompress "residual layer" "$W/e.raw" \
    sh -c "cat '$W/ll-u16-12.dcv' | '$P-decompress' - '$W/e.raw'"
must_fail "--max-error 70000" compress "max-error" "$W/bad.dcv" "$P-compress" "$W/ll.raw" "$W/bad.dcv" \
    --dims 45x38x33 --type u16 --bits 12 --max-error 70000
# --max-error E without --scale makes two files, the paper's steps at s = 1024 and flat steps
# at 4 E (what --profile mse alone gives), and keeps the smaller: the same bytes as the smaller
# of the two made one at a time, each within E, no temporary file left; over these bounds each
# candidate wins at least once.
wins=""
"$P-phantom-raw" "$W/ll.raw" --dims 64x64x64 --type u8 --kind ct
for e in 4 16; do
    "$P-compress" "$W/ll.raw" "$W/auto.dcv" --dims 64x64x64 --type u8 --max-error $e --quiet
    "$P-compress" "$W/ll.raw" "$W/ca.dcv" --dims 64x64x64 --type u8 --max-error $e --scale 1024 --quiet
    "$P-compress" "$W/ll.raw" "$W/cb.dcv" --dims 64x64x64 --type u8 --max-error $e --profile mse --quiet
    sa=$(wc -c <"$W/ca.dcv"); sb=$(wc -c <"$W/cb.dcv")
    if [ "$sb" -lt "$sa" ]; then want=cb; else want=ca; fi
    wins="$wins $want"
    if cmp -s "$W/auto.dcv" "$W/$want.dcv"; then ok "--max-error $e: the smaller candidate ($want: $sa / $sb bytes)"
    else bad "--max-error $e: not the smaller candidate ($sa / $sb bytes, got $(wc -c <"$W/auto.dcv"))"; fi
    run "--max-error $e (two candidates): within $e" sh -c "'$P-decompress' '$W/auto.dcv' '$W/me.out' &&
        '$P-compare-raw' '$W/ll.raw' '$W/me.out' --dims 64x64x64 --type u8 --max-err $e"
done
case "$wins" in *ca*cb*|*cb*ca*) ok "--max-error: each candidate won somewhere ($wins)" ;;
    *) bad "--max-error: one candidate always won ($wins)" ;; esac
if ls "$W"/.auto.dcv.* >/dev/null 2>&1; then bad "--max-error: a temporary file left"; else ok "--max-error: no temporary file left"; fi
# --lossless alone: its lossy layer is the mse profile's at s = 1024 (the same bytes as spelled out)
"$P-compress" "$W/ll.raw" "$W/l1.dcv" --dims 64x64x64 --type u8 --lossless --quiet
"$P-compress" "$W/ll.raw" "$W/l2.dcv" --dims 64x64x64 --type u8 --lossless --profile mse --scale 1024 --quiet
if cmp -s "$W/l1.dcv" "$W/l2.dcv"; then ok "--lossless: the mse lossy layer at s = 1024"
else bad "--lossless: not the mse lossy layer at s = 1024"; fi
run "--lossless (mse lossy layer): exact" sh -c "'$P-decompress' '$W/l1.dcv' '$W/l1.out' && cmp '$W/ll.raw' '$W/l1.out'"

# ---- --threads: the same file for every thread count -------------------------
# compress from a raw file and from a gzip NRRD (a forward-only reader), the
# phantom tool (both kinds), and the --target-snr search (measure-only runs).
"$P-phantom-raw" "$W/th.raw" --dims 70x61x65 --kind ct
{ printf 'NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 70 61 65\nencoding: gzip\nendian: little\n\n'
  gzip -c "$W/th.raw"; } >"$W/th.nrrd"
"$P-compress" "$W/th.raw" "$W/th1.dcv" --dims 70x61x65 --type u16 --bits 12 --threads 1 --quiet
for n in 2 3 4 9; do
    run "compress --threads $n = --threads 1" sh -c "'$P-compress' '$W/th.raw' '$W/thn.dcv' --dims 70x61x65 --type u16 --bits 12 --threads $n --quiet &&
        cmp '$W/th1.dcv' '$W/thn.dcv'"
    run "compress gzip NRRD --threads $n = raw --threads 1" sh -c "'$P-compress' '$W/th.nrrd' '$W/thg.dcv' --bits 12 --threads $n --quiet &&
        cmp '$W/th1.dcv' '$W/thg.dcv'"
done
run "compress, default threads = --threads 1" sh -c "'$P-compress' '$W/th.raw' '$W/thd.dcv' --dims 70x61x65 --type u16 --bits 12 --quiet &&
    cmp '$W/th1.dcv' '$W/thd.dcv'"
run "compress --target-snr 40 --threads 3 = --threads 1" sh -c "'$P-compress' '$W/th.raw' '$W/ts1.dcv' --dims 70x61x65 --type u16 --bits 12 --target-snr 40 --threads 1 >'$W/ts1.txt' &&
    '$P-compress' '$W/th.raw' '$W/ts3.dcv' --dims 70x61x65 --type u16 --bits 12 --target-snr 40 --threads 3 >'$W/ts3.txt' &&
    cmp '$W/ts1.dcv' '$W/ts3.dcv' && sed 's/ts1.dcv/X/' '$W/ts1.txt' >'$W/ts1.cmp' && sed 's/ts3.dcv/X/' '$W/ts3.txt' >'$W/ts3.cmp' &&
    cmp '$W/ts1.cmp' '$W/ts3.cmp'"
for spec in "shepp u16 12 45x37x33" "ct i16 16 66x31x64" "ct u8 8 30x70x31"; do
    read -r ki ty bi di <<<"$spec"
    "$P-phantom" "$W/ph1.dcv" --kind "$ki" --dims "$di" --type "$ty" --bits "$bi" --threads 1 --quiet
    for n in 2 4; do
        run "phantom --kind $ki $ty/$bi $di --threads $n = --threads 1" sh -c "'$P-phantom' '$W/phn.dcv' --kind $ki --dims $di --type $ty --bits $bi --threads $n --quiet &&
            cmp '$W/ph1.dcv' '$W/phn.dcv'"
    done
done
must_fail "compress --threads 0" compress "threads" "$W/bad.dcv" "$P-compress" "$W/th.raw" "$W/bad.dcv" \
    --dims 70x61x65 --type u16 --threads 0
must_fail "phantom --threads 257" phantom "threads" "$W/bad.dcv" "$P-phantom" "$W/bad.dcv" --dims 8x8x8 --threads 257

# ---- slice ----------------------------------------------------------------------
for ax in "x 0" "y 25" "z 39" "z 20"; do
    read -r axis index <<<"$ax"
    if "$P-slice" "$W/p16.dcv" "$W/s.png" --axis "$axis" --index "$index" >"$W/out" 2>"$W/err" &&
        png_sig "$W/s.png"; then
        ok "slice axis $axis index $index is a PNG"
    else
        bad "slice axis $axis index $index"
    fi
done
run "slice with window/level" "$P-slice" "$W/p16.dcv" "$W/s.png" --axis z --index 20 --window 1000 --level 900
# The default window: the slice's 0.5th..99.5th percentiles (nearest rank), worked out here by
# sorting the decompressed slice's 3,500 values; the picture must be the one the explicit window
# gives, and not the declared range's (0..4095: the CT-like phantom uses about half of it).
"$P-phantom-raw" "$W/ct.raw" --dims $D --kind ct
"$P-compress" "$W/ct.raw" "$W/ct.dcv" --dims $D --type u16 --bits 12 --scale 0.5 --quiet
"$P-decompress" "$W/ct.dcv" "$W/ct.out"
od -An -tu2 -v -j $((20 * 70 * 50 * 2)) -N $((70 * 50 * 2)) "$W/ct.out" | tr -s ' ' '\n' | grep . | sort -n >"$W/sv"
plo=$(sed -n "$(awk 'BEGIN { v = 0.005 * 3500; n = int(v); if (n < v) n++; print n }')p" "$W/sv")
phi=$(sed -n "$(awk 'BEGIN { v = 0.995 * 3500; n = int(v); if (n < v) n++; print n }')p" "$W/sv")
"$P-slice" "$W/ct.dcv" "$W/sa.png" --axis z --index 20 2>"$W/err" || true
"$P-slice" "$W/ct.dcv" "$W/sw.png" --axis z --index 20 --window $((phi - plo)) \
    --level "$(awk -v a="$plo" -v b="$phi" 'BEGIN { print (a + b) / 2 }')" 2>"$W/err" || true
"$P-slice" "$W/ct.dcv" "$W/sd.png" --axis z --index 20 --declared-window 2>"$W/err" || true
"$P-slice" "$W/ct.dcv" "$W/sd2.png" --axis z --index 20 --window 4095 --level 2047.5 2>"$W/err" || true
if [ "$(wc -l <"$W/sv")" = 3500 ] && [ -s "$W/sa.png" ] && cmp -s "$W/sa.png" "$W/sw.png" && ! cmp -s "$W/sa.png" "$W/sd.png"; then
    ok "slice: default window = the slice's percentiles $plo..$phi"
else
    bad "slice: auto window (percentiles $plo..$phi)"
fi
if cmp -s "$W/sd.png" "$W/sd2.png"; then ok "slice --declared-window = --window 4095 --level 2047.5"; else bad "slice --declared-window"; fi
must_fail "slice --declared-window with --window" slice "declared-window" "$W/e.png" \
    "$P-slice" "$W/p16.dcv" "$W/e.png" --axis z --index 20 --declared-window --window 10

# ---- info ------------------------------------------------------------------------
run "info" "$P-info" "$W/p16.dcv"
if grep -q "^index .* 3 x 2 x 2 = 12 macro-blocks" "$W/out" && [ "$(grep -c '^[0-9]' "$W/out")" -eq 12 ]; then
    ok "info lists 12 macro-blocks"
else
    bad "info listing"
fi
run "info --check" "$P-info" "$W/p16.dcv" --check --summary

# ---- errors ------------------------------------------------------------------------
must_fail "missing input" compress "nothing.raw: cannot open" "$W/e.dcv" \
    "$P-compress" "$W/nothing.raw" "$W/e.dcv" --dims $D --type u16
must_fail "raw shorter than --dims" compress "is 280000 bytes, but .* needs 287000" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims 70x50x41 --type u16 --bits 12
must_fail "raw longer than --dims" compress "is 280000 bytes, .* needs 273000" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims 70x50x39 --type u16
must_fail "dims with trailing garbage" compress "--dims" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims 70x50x40x --type u16
must_fail "zero dimension" compress "--dims" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims 70x0x40 --type u16
must_fail "dimension over the limit" phantom-raw "--dims" "$W/e.raw" \
    "$P-phantom-raw" "$W/e.raw" --dims 16777217x1x1
must_fail "voxels above --bits" compress "bit depth" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims $D --type u16 --bits 10
must_fail "bad --scale" compress "--scale" "$W/e.dcv" \
    "$P-compress" "$W/p16.raw" "$W/e.dcv" --dims $D --type u16 --scale 0
must_fail "unknown option" info "--frobnicate" - "$P-info" "$W/p16.dcv" --frobnicate
gzip -c "$W/p16.raw" >"$W/p16.raw.gz"
{ nrrd_head gzip little; echo; head -c $(($(wc -c <"$W/p16.raw.gz") / 2)) "$W/p16.raw.gz"; } >"$W/short.nrrd"
must_fail "truncated gzip NRRD" compress "short.nrrd: .*(gzip|end)" "$W/e.dcv" \
    "$P-compress" "$W/short.nrrd" "$W/e.dcv" --bits 12
{ nrrd_head raw little | sed 's/^sizes: .*/sizes: 70 50/'; echo; } >"$W/bad.nrrd"
must_fail "bad NRRD sizes" compress "bad.nrrd: .*sizes" "$W/e.dcv" \
    "$P-compress" "$W/bad.nrrd" "$W/e.dcv"
{ nrrd_head raw little; echo; head -c 1000 "$W/p16.raw"; } >"$W/shortraw.nrrd"
must_fail "NRRD raw data too short" compress "shortraw.nrrd: has 1000 bytes of data, .* needs 280000" \
    "$W/e.dcv" "$P-compress" "$W/shortraw.nrrd" "$W/e.dcv"
must_fail "NRRD vs --dims" compress "disagree" "$W/e.dcv" \
    "$P-compress" "$W/a.nrrd" "$W/e.dcv" --dims 70x50x39
must_fail "not a dcv file" info "p16.raw: .*magic" - "$P-info" "$W/p16.raw"
must_fail "slice index out of range" slice "index 40" "$W/e.png" \
    "$P-slice" "$W/p16.dcv" "$W/e.png" --axis z --index 40
must_fail "output directory missing" decompress "cannot create" - \
    "$P-decompress" "$W/p16.dcv" "$W/no/such/dir/e.raw"

size=$(wc -c <"$W/p16.dcv")
head -c $((size - 100)) "$W/p16.dcv" >"$W/trunc.dcv"
must_fail "truncated .dcv: decompress" decompress "trunc.dcv: " "$W/e.raw" \
    "$P-decompress" "$W/trunc.dcv" "$W/e.raw"
must_fail "truncated .dcv: decompress --threads 3" decompress "trunc.dcv: " "$W/e.raw" \
    "$P-decompress" "$W/trunc.dcv" "$W/e.raw" --threads 3
must_fail "truncated .dcv: slice" slice "trunc.dcv: " "$W/e.png" \
    "$P-slice" "$W/trunc.dcv" "$W/e.png" --axis z --index 39
must_fail "truncated .dcv: info --check" info "trunc.dcv: " - \
    "$P-info" "$W/trunc.dcv" --check

# A flipped byte in the middle of the AC section.
ac=$("$P-info" "$W/p16.dcv" --summary | sed -n 's/.* AC \([0-9]*\) (\([0-9]*\) bytes).*/\1 \2/p')
read -r ac_off ac_size <<<"$ac"
cp "$W/p16.dcv" "$W/flip.dcv"
flip "$W/flip.dcv" $((ac_off + ac_size / 2))
run "flipped byte: info without --check reads no coded data" "$P-info" "$W/flip.dcv"
must_fail "flipped byte: info --check" info "flip.dcv: macro-block [0-9]+: " - \
    "$P-info" "$W/flip.dcv" --check --summary
must_fail "flipped byte: decompress" decompress "flip.dcv: macro-block [0-9]+: " "$W/e.raw" \
    "$P-decompress" "$W/flip.dcv" "$W/e.raw"
for n in 1 2 3; do
    must_fail "flipped byte: decompress --threads $n" decompress "flip.dcv: macro-block [0-9]+: " "$W/e.raw" \
        "$P-decompress" "$W/flip.dcv" "$W/e.raw" --threads $n
done
# dctvol-slice decodes only the macro-blocks its slice crosses: a slice in the
# other layer of the 3x2x2 grid does not see the damage.
mb=$(sed -n 's/.*macro-block \([0-9]*\):.*/\1/p' "$W/err")
pz=$("$P-info" "$W/flip.dcv" | awk -v mb="$mb" '$1 == mb { gsub(/[()]/, "", $2); split($2, p, ","); print p[3] }')
if [ "$pz" = 0 ]; then far=39 near=0; else far=0 near=39; fi
run "flipped byte: slice away from macro-block $mb works" \
    "$P-slice" "$W/flip.dcv" "$W/s.png" --axis z --index $far
must_fail "flipped byte: slice through macro-block $mb" slice "macro-block $mb: " "$W/e.png" \
    "$P-slice" "$W/flip.dcv" "$W/e.png" --axis z --index $near
# An existing output survives a failed run untouched.
echo keep >"$W/keep.raw"
"$P-decompress" "$W/flip.dcv" "$W/keep.raw" 2>/dev/null || true
if [ "$(cat "$W/keep.raw")" = keep ]; then ok "failed run keeps the old output"; else bad "failed run clobbered the old output"; fi

# The second decoder (tests/ref/ref_decode.c, written from docs/FORMAT.md alone)
# on every valid .dcv this script made: the same voxels as dctvol-decompress,
# and every whole-file rule kept (segment layout, exact index ranges, nothing
# after the end). REF is its binary (make test passes build/tests/ref_decode).
if [ -n "${REF:-}" ] && [ -x "$REF" ]; then
    nref=0
    for f in "$W"/*.dcv; do
        "$P-info" "$f" --summary >/dev/null 2>&1 || continue # the damaged ones
        "$P-decompress" "$f" "$W/ref-a.raw" --threads 1 2>/dev/null || continue
        if "$REF" "$f" "$W/ref-b.raw" >/dev/null 2>"$W/ref.err" && cmp -s "$W/ref-a.raw" "$W/ref-b.raw"; then
            nref=$((nref + 1))
        else
            bad "reference decoder on $(basename "$f"): $(head -c 300 "$W/ref.err")"
        fi
    done
    if [ "$nref" -ge 10 ]; then ok "reference decoder: $nref files, the same voxels as dctvol-decompress"
    else bad "reference decoder: only $nref files compared"; fi
    cp "$W/p16.dcv" "$W/tail.dcv" && printf 'x' >>"$W/tail.dcv"
    must_fail "a byte after the end: decompress" decompress "tail.dcv: .*after the end" "$W/e.raw" \
        "$P-decompress" "$W/tail.dcv" "$W/e.raw"
    if "$REF" "$W/tail.dcv" >/dev/null 2>&1; then bad "reference decoder accepts a byte after the end"
    else ok "reference decoder rejects a byte after the end"; fi
else
    echo "skip reference decoder comparison (REF not set or not built)"
fi

test_end
