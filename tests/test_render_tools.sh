#!/usr/bin/env bash
# tests/test_render_tools.sh - end-to-end test of dctvol-render and
# dctvol-compare.
#
# Run from the repository root after `make tools`:   bash tests/test_render_tools.sh
# BIN=dir selects another directory of tool binaries (default build).
# Makes its volumes itself (the built-in phantom), renders the .dcv and its
# raw original with every preset and both ray-segment paths, checks that
# tiled rendering, exact skipping and a --tf copy of a preset give identical
# pictures, that the compressed rendering is close to the original, the
# --stats keys, --tf parsing (errors name the line), and that every failure
# gives a non-zero exit, one line on stderr naming the tool and no output
# file. Prints "N passed, M failed" and exits non-zero when anything failed.
set -eu

BIN=${BIN:-build}
for t in phantom-raw compress render compare slice; do
    if [ ! -x "$BIN/dctvol-$t" ]; then
        echo "test_render_tools.sh: $BIN/dctvol-$t missing (run make tools first)" >&2
        exit 2
    fi
done
# shellcheck source=tests/common.sh
. "$(dirname "$0")/common.sh"
test_begin render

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

# key FILE KEY: the value of "KEY: value" in FILE.
key() { sed -n "s/^$2: //p" "$1" | head -n 1; }

# ge A B: A >= B as numbers ("inf" is the largest).
ge() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "inf") exit 0; exit !(a + 0 >= b + 0) }'; }

png_sig() { [ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" = 89504e470d0a1a0a ]; }

# same NAME A.png B.png: dctvol-compare must say psnr_db: inf.
same() {
    if "$P-compare" "$2" "$3" >"$W/cmp" 2>"$W/err" && [ "$(tail -n 1 "$W/cmp")" = "psnr_db: inf" ]; then
        ok "$1"
    else
        cp "$W/cmp" "$W/err" 2>/dev/null || true
        bad "$1"
    fi
}

# close NAME A.png B.png DB: PSNR of the two at least DB (and printed).
close() {
    if "$P-compare" "$2" "$3" >"$W/cmp" 2>"$W/err"; then
        local db
        db=$(key "$W/cmp" psnr_db)
        if ge "$db" "$4"; then ok "$1 ($db dB)"; else bad "$1: $db dB < $4 dB"; fi
    else
        bad "$1: compare failed"
    fi
}

P="$BIN/dctvol"
D=64x48x40 # a 3x2x2 grid of macro-blocks, the last ones shrunk
RAW="--dims $D --type u16 --bits 12"
S=96x80

# ---- inputs ---------------------------------------------------------------------
"$P-phantom-raw" "$W/p.raw" --dims $D
"$P-compress" "$W/p.raw" "$W/p.dcv" $RAW --scale 0.5 --quiet

# ---- help ---------------------------------------------------------------------------
for t in render compare; do
    if "$P-$t" --help >"$W/out" 2>"$W/err" && grep -q "^usage: dctvol-$t" "$W/out"; then
        ok "$t --help"
    else
        bad "$t --help"
    fi
done
if "$P-render" --help | grep -q "fraction"; then ok "render --help documents the preset units"; else bad "render --help: preset units"; fi

# ---- every preset, compressed and original, both paths --------------------------------
presets="ct-bone ct-skin ct-bone-skin mri-brain mri-head mip phantom ct-phantom"
for pr in $presets; do
    for path in float fixed; do
        if "$P-render" "$W/p.dcv" "$W/$pr-$path.png" --preset $pr --$path --size $S --view 30,20 \
            >"$W/out" 2>"$W/err" && png_sig "$W/$pr-$path.png"; then
            ok "render .dcv --preset $pr --$path"
        else
            bad "render .dcv --preset $pr --$path"
        fi
        if "$P-render" "$W/p.raw" "$W/$pr-$path-raw.png" $RAW --preset $pr --$path --size $S \
            --view 30,20 >"$W/out" 2>"$W/err" && png_sig "$W/$pr-$path-raw.png"; then
            ok "render raw --preset $pr --$path"
        else
            bad "render raw --preset $pr --$path"
        fi
    done
done
# The phantom at s = 0.5 is close to its original; the fixed path close to the float one.
# (--fit volume: a raw input has no index and is framed by the volume, so the .dcv is too)
for pr in phantom mip ct-bone-skin; do
    "$P-render" "$W/p.dcv" "$W/$pr-float-vol.png" --preset $pr --float --size $S --view 30,20 --fit volume \
        >"$W/out" 2>"$W/err" || true
done
close "phantom: .dcv vs original" "$W/phantom-float-vol.png" "$W/phantom-float-raw.png" 25
close "mip: .dcv vs original" "$W/mip-float-vol.png" "$W/mip-float-raw.png" 30
close "ct-bone-skin: .dcv vs original" "$W/ct-bone-skin-float-vol.png" "$W/ct-bone-skin-float-raw.png" 25
for pr in phantom mip ct-bone-skin; do
    close "$pr: --fixed vs --float" "$W/$pr-fixed.png" "$W/$pr-float.png" 30
done
if "$P-compare" "$W/phantom-float.png" "$W/mip-float.png" >"$W/cmp" 2>"$W/err" &&
    ! ge "$(key "$W/cmp" psnr_db)" 40; then
    ok "different presets give different pictures"
else
    bad "phantom and mip pictures alike"
fi

# ---- tiles: the same picture with a 64x48 accumulation buffer ---------------------------
for spec in "dcv phantom float" "dcv phantom fixed" "raw phantom float" "dcv mip float" \
    "raw ct-bone-skin fixed"; do
    read -r src pr path <<<"$spec"
    if [ "$src" = dcv ]; then in="$W/p.dcv" extra=""; else in="$W/p.raw" extra=$RAW; fi
    "$P-render" "$in" "$W/full.png" $extra --preset $pr --$path --size 160x120 --view 40,25,10 2>"$W/err" || true
    "$P-render" "$in" "$W/tiled.png" $extra --preset $pr --$path --size 160x120 --view 40,25,10 \
        --tile 64x48 2>"$W/err" || true
    same "--tile 64x48 = whole image ($src $pr --$path)" "$W/full.png" "$W/tiled.png"
done
run "--tile larger than the image" "$P-render" "$W/p.dcv" "$W/t.png" --preset phantom --size $S --tile 1000x1000
"$P-render" "$W/p.dcv" "$W/v0.png" --preset phantom --size $S
same "--tile larger than the image = whole image" "$W/t.png" "$W/v0.png"
"$P-render" "$W/p.dcv" "$W/t1.png" --preset phantom --size 37x23 --tile 1x1
"$P-render" "$W/p.dcv" "$W/t2.png" --preset phantom --size 37x23
same "--tile 1x1 = whole image" "$W/t1.png" "$W/t2.png"

# ---- bands of tiles kept in memory or spilled to a temporary file ---------------------------
# The same pixels (decoded, and the same PNG bytes: one encoder, the same rows).
for extra in "" "--alpha" "--fixed --background 10,20,30"; do
    "$P-render" "$W/p.dcv" "$W/bm.png" --preset ct-bone-skin --size 160x120 --view 40,25,10 --tile 64x48 --no-spill $extra --stats >"$W/bm.txt"
    "$P-render" "$W/p.dcv" "$W/bf.png" --preset ct-bone-skin --size 160x120 --view 40,25,10 --tile 64x48 --spill $extra --stats >"$W/bf.txt"
    "$P-render" "$W/p.dcv" "$W/bw.png" --preset ct-bone-skin --size 160x120 --view 40,25,10 $extra
    same "--spill = --no-spill ($extra)" "$W/bf.png" "$W/bm.png"
    same "--spill = whole image ($extra)" "$W/bf.png" "$W/bw.png"
    run "--spill: the same PNG bytes ($extra)" cmp "$W/bf.png" "$W/bm.png"
done
if [ "$(key "$W/bf.txt" band)" = file ] && [ "$(key "$W/bf.txt" spill_bytes)" = $((160 * 120 * 3)) ] &&
    [ "$(key "$W/bm.txt" band)" = memory ] && [ "$(key "$W/bm.txt" spill_bytes)" = 0 ] &&
    [ "$(key "$W/bm.txt" band_bytes)" = $((160 * 48 * 4)) ]; then
    ok "--stats: band file, 160x120x3 bytes spilled; band memory, 160x48x4 bytes"
else
    bad "--stats: band $(key "$W/bf.txt" band) spill_bytes $(key "$W/bf.txt" spill_bytes), band $(key "$W/bm.txt" band) band_bytes $(key "$W/bm.txt" band_bytes)"
fi
# By default a band over 1 MiB goes to the file; one tile across needs no band.
"$P-render" "$W/p.dcv" "$W/ba.png" --preset ct-bone-skin --size 700x400 --tile 350x400 --stats >"$W/ba.txt"
"$P-render" "$W/p.dcv" "$W/bb.png" --preset ct-bone-skin --size 700x400 --tile 700x40 --stats >"$W/bb.txt"
same "auto band (file) = one tile across" "$W/ba.png" "$W/bb.png"
if [ "$(key "$W/ba.txt" band)" = file ] && [ "$(key "$W/bb.txt" band)" = none ] &&
    [ "$(key "$W/bb.txt" band_bytes)" = $((700 * 4)) ]; then
    ok "--stats: 700x400x4 bytes of band go to a file, one tile across keeps one row"
else
    bad "--stats: band $(key "$W/ba.txt" band), $(key "$W/bb.txt" band) $(key "$W/bb.txt" band_bytes)"
fi

# ---- threads, frames, the cache: the same bytes whatever their number -----------------------
# --threads 1 is the one-thread loop, the others the library's pool; the PNG
# bytes must be equal (one encoder, the same pixels).
for spec in "dcv phantom float" "dcv ct-bone-skin fixed" "dcv mip float" "dcv mip fixed" \
    "raw ct-bone-skin float" "raw phantom fixed" "dcv ct-skin fixed --tile 50x30" \
    "dcv ct-bone float --spacing 1,1,2" "dcv phantom float --dc-approx 0,2" "dcv ct-bone-skin float --termination 1"; do
    read -r src pr path extra <<<"$spec"
    if [ "$src" = dcv ]; then in="$W/p.dcv" opt=""; else in="$W/p.raw" opt=$RAW; fi
    "$P-render" "$in" "$W/th1.png" $opt --preset $pr --$path --size 150x110 --view 35,25,5 --zoom 1.4 ${extra:-} \
        --threads 1 2>"$W/err" || true
    for n in 2 3 5; do
        "$P-render" "$in" "$W/thn.png" $opt --preset $pr --$path --size 150x110 --view 35,25,5 --zoom 1.4 ${extra:-} \
            --threads $n --stats >"$W/thn.txt" 2>"$W/err" || true
        run "--threads $n: the same PNG bytes as --threads 1 ($src $pr --$path ${extra:-})" cmp "$W/th1.png" "$W/thn.png"
    done
    if [ "$(key "$W/thn.txt" threads)" = 5 ]; then ok "--stats: threads 5"; else bad "--stats: threads $(key "$W/thn.txt" threads)"; fi
done
# The automatic MIP window (a MIP transfer function without mip-window): black at the 0.5th
# percentile (nearest rank) of the 8^3 blocks' means, white at the largest macro-block maximum.
# On one macro-block (32^3: its blocks on the global 8-grid) of constant 8^3 blocks (exact at
# s = 1: docs/ACCURACY.md) both are known here: awk works out the 64 block values; rank
# ceil(0.005 x 64) = 1 is the smallest.
perl -e 'for $z (0..31) { for $y (0..31) { print pack("S<*", map {
    500 + 7 * (((int($_ / 8)) * 13 + int($y / 8) * 7 + int($z / 8) * 3 + 5) % 200) } 0..31) } }' >"$W/blk.raw"
"$P-compress" "$W/blk.raw" "$W/blk.dcv" --dims 32x32x32 --type u16 --bits 12 --quiet
read -r mlo mhi <<<"$(awk 'BEGIN { for (x = 0; x < 4; x++) for (y = 0; y < 4; y++) for (z = 0; z < 4; z++)
    v[n++] = 500 + 7 * ((x * 13 + y * 7 + z * 3 + 5) % 200)
    for (i = 0; i < n; i++) for (j = i + 1; j < n; j++) if (v[j] < v[i]) { t = v[i]; v[i] = v[j]; v[j] = t }
    print v[0], v[n - 1] }')"
printf 'units value\nmode mip\nmip-window %s %s\n' "$mlo" "$mhi" >"$W/mipw.tf"
printf 'units value\nmode mip\nmip-window 0 4095\n' >"$W/mipd.tf"
"$P-render" "$W/blk.dcv" "$W/mipa.png" --preset mip --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
"$P-render" "$W/blk.dcv" "$W/mipw.png" --tf "$W/mipw.tf" --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
"$P-render" "$W/blk.dcv" "$W/mipd.png" --tf "$W/mipd.tf" --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
same "--preset mip: automatic window = mip-window $mlo $mhi (worked out)" "$W/mipa.png" "$W/mipw.png"
if [ "$("$P-compare" "$W/mipa.png" "$W/mipd.png" | tail -n 1)" != "psnr_db: inf" ]; then
    ok "--preset mip: the automatic window is not the value range's"
else
    bad "--preset mip: automatic window = value range"
fi

# The MRI presets on a .dcv: placed by the blocks' histogram. b = 0.5th percentile of the block
# means, t = Otsu's threshold, r = 95th percentile of the blocks above t, worked out here by awk
# on one macro-block of constant 8^3 blocks (their means exact); the transfer functions written
# from them by the formulas of docs/RENDER.md must give the presets' pictures bit for bit.
perl -e 'for $z (0..31) { for $y (0..31) { print pack("S<*", map { my $h = (int($_ / 8) * 13 + int($y / 8) * 7 + int($z / 8) * 3);
    $h % 4 == 0 ? 10 + $h % 3 : 300 + 37 * ($h % 11) } 0..31) } }' >"$W/mr.raw"
"$P-compress" "$W/mr.raw" "$W/mr.dcv" --dims 32x32x32 --type u16 --bits 12 --quiet
read -r mb mt mr <<<"$(awk 'BEGIN { for (x = 0; x < 4; x++) for (y = 0; y < 4; y++) for (z = 0; z < 4; z++) {
        h = x * 13 + y * 7 + z * 3; v = h % 4 == 0 ? 10 + h % 3 : 300 + 37 * (h % 11); c[v]++; n++ }
    for (k = 0; k < 4096; k++) { tot += c[k]; sum += k * c[k] }
    best = -1; w0 = 0; s0 = 0
    for (k = 0; k < 4096; k++) { w0 += c[k]; s0 += k * c[k]; w1 = tot - w0; if (w0 == 0 || w1 == 0) continue
        d = s0 / w0 - (sum - s0) / w1; if (w0 * w1 * d * d > best) { best = w0 * w1 * d * d; t = k } }
    seen = 0; for (k = 0; k < 4096; k++) { seen += c[k]; if (seen >= 1) { b = k; break } } # rank ceil(0.005 x 64) = 1
    m = 0; for (k = t + 1; k < 4096; k++) m += c[k]; rank = int(0.95 * m); if (rank < 0.95 * m) rank++
    seen = 0; for (k = t + 1; k < 4096; k++) { seen += c[k]; if (seen >= rank) { r = k; break } }
    print b, t, r }')"
awk -v b="$mb" -v t="$mt" -v r="$mr" 'BEGIN { w = r - b
    printf "units value\nalpha %.9g 0\nalpha %.9g 0.18\nalpha %.9g 0.18\nalpha %.9g 0\n", b + 0.895 * w, b + 0.984 * w, b + 1.051 * w, b + 1.096 * w
    printf "color %.9g 0.95 0.80 0.70\ncolor %.9g 1.00 0.95 0.90\ngradient off\nshading on\n", b + 0.895 * w, b + 1.051 * w
    printf "ambient 0.35\ndiffuse 0.65\nspecular 0.2\nshininess 16\n" }' >"$W/mrb.tf"
awk -v b="$mb" -v t="$mt" -v r="$mr" 'BEGIN {
    printf "units value\nalpha %.9g 0\nalpha %.9g 0.9\ncolor %.9g 0.85 0.62 0.50\n", b + 0.5 * (t - b), t, b + 0.5 * (t - b)
    printf "color %.9g 0.98 0.84 0.72\ngradient on %.9g\nshading on\nambient 0.25\n", r, 0.116 * (t - b)
    printf "diffuse 0.75\nspecular 0.15\nshininess 12\n" }' >"$W/mrh.tf"
for spec in "mri-brain mrb" "mri-head mrh"; do
    read -r pr f <<<"$spec"
    "$P-render" "$W/mr.dcv" "$W/$f-p.png" --preset $pr --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
    "$P-render" "$W/mr.dcv" "$W/$f-t.png" --tf "$W/$f.tf" --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
    same "--preset $pr on a .dcv = its shape at b, t, r = $mb, $mt, $mr (worked out)" "$W/$f-p.png" "$W/$f-t.png"
done
# and not the fraction preset (values 10..670 of 4095 would fall outside its band)
"$P-render" --print-preset mri-head >"$W/mrf.tf"
"$P-render" "$W/mr.dcv" "$W/mrh-f.png" --tf "$W/mrf.tf" --size $S --view 30,20 >"$W/out" 2>"$W/err" || true
if [ "$("$P-compare" "$W/mrh-p.png" "$W/mrh-f.png" | tail -n 1)" != "psnr_db: inf" ]; then
    ok "--preset mri-head on a .dcv is not the fraction preset"
else
    bad "--preset mri-head = the fraction preset"
fi

# a turntable: frame k is the single render at azimuth 30 + k * 40 (framing the volume: --fit
# content keeps one scale for a turntable, tested below); named out-0000.png ... ; the cache
# changes nothing but the work
rm -f "$W"/orb-*.png "$W"/orbc-*.png
run "--frames 4 --orbit 40" "$P-render" "$W/p.dcv" "$W/orb.png" --preset ct-bone-skin --size 120x100 --view 30,20 \
    --frames 4 --orbit 40 --stats --threads 2 --fit volume
if [ "$(ls "$W"/orb-*.png | wc -l)" = 4 ] && [ -e "$W/orb-0003.png" ] && [ ! -e "$W/orb.png" ]; then
    ok "--frames 4: orb-0000.png .. orb-0003.png"
else
    bad "--frames 4: files $(ls "$W" | grep orb | tr '\n' ' ')"
fi
if [ "$(grep -c '^frame: ' "$W/out")" = 4 ] && [ "$(grep -c '^time_ms: ' "$W/out")" = 4 ] &&
    [ "$(grep '^frame: ' "$W/out" | tail -n 1)" = "frame: 3" ]; then
    ok "--frames --stats: one block per frame"
else
    bad "--frames --stats: $(grep -c '^frame: ' "$W/out") frame lines"
fi
# warm frames: the last one takes its macro-blocks from the cache
last_cached=$(grep '^mb_cached: ' "$W/out" | tail -n 1 | sed 's/.*: //')
last_rendered=$(grep '^mb_rendered: ' "$W/out" | tail -n 1 | sed 's/.*: //')
first_cached=$(key "$W/out" mb_cached)
if [ "$first_cached" = 0 ] && [ "$last_cached" -gt 0 ] && [ "$last_cached" -le "$last_rendered" ]; then
    ok "--frames: frame 0 decodes, later frames reuse ($last_cached of $last_rendered from the cache)"
else
    bad "--frames: mb_cached $first_cached then $last_cached of $last_rendered"
fi
for k in 0 1 2 3; do
    "$P-render" "$W/p.dcv" "$W/orbs.png" --preset ct-bone-skin --size 120x100 --view $((30 + 40 * k)),20 --threads 1 \
        --fit volume
    run "frame $k = one render at azimuth $((30 + 40 * k))" cmp "$W/orbs.png" "$W/orb-000$k.png"
done
"$P-render" "$W/p.dcv" "$W/orbc.png" --preset ct-bone-skin --size 120x100 --view 30,20 --frames 4 --orbit 40 \
    --cache 0 --fixed --threads 1 --stats >"$W/c0.txt"
"$P-render" "$W/p.dcv" "$W/orbd.png" --preset ct-bone-skin --size 120x100 --view 30,20 --frames 4 --orbit 40 \
    --cache 64K --fixed --threads 3 --tile 40x40 --stats >"$W/c1.txt"
for k in 0 1 2 3; do
    run "--cache 0 = --cache 64K --threads 3 --tile (frame $k)" cmp "$W/orbc-000$k.png" "$W/orbd-000$k.png"
done
if [ "$(grep '^mb_cached: ' "$W/c0.txt" | sort -u)" = "mb_cached: 0" ] && [ "$(key "$W/c1.txt" cache_bytes)" = 65536 ]; then
    ok "--cache 0 caches nothing; --cache 64K is 65536 bytes"
else
    bad "--cache: $(key "$W/c0.txt" mb_cached) $(key "$W/c1.txt" cache_bytes)"
fi
run "--frames 3 (default orbit: 120 degrees)" "$P-render" "$W/p.dcv" "$W/o3.png" --preset phantom --size 40x40 --frames 3
"$P-render" "$W/p.dcv" "$W/o3s.png" --preset phantom --size 40x40 --view 240,0
run "--frames 3: frame 2 at azimuth 240" cmp "$W/o3s.png" "$W/o3-0002.png"
run "--frames: no extension" "$P-render" "$W/p.dcv" "$W/noext" --preset phantom --size 20x20 --frames 2
if [ -e "$W/noext-0000" ] && [ -e "$W/noext-0001" ]; then ok "--frames: noext-0000, noext-0001"; else bad "--frames: no extension"; fi
must_fail "--threads 0" render "--threads" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --threads 0
must_fail "--threads 300" render "--threads" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --threads 300
must_fail "--frames 0" render "--frames" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --frames 0
must_fail "--orbit without --frames" render "--orbit" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --orbit 10
must_fail "--cache 12Q" render "--cache" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --cache 12Q
# ---- values in Hounsfield units (a geometry block with a rescale and unit HU) ----------------
# The phantom's 12-bit values v as CT numbers v - 1000: "units HU" positions become stored values
# p + 1000 exactly, so an HU transfer function is the same picture as its stored-value twin; on
# that file --preset ct-bone takes ct-bone-hu, and "units HU" is refused where no HU is declared.
"$P-compress" "$W/p.raw" "$W/hu.dcv" $RAW --scale 0.5 --rescale 1,-1000 --unit HU --quiet
printf 'units HU\nalpha 300 0\nalpha 800 0.9\ncolor 300 0.8 0.6 0.4\ncolor 1250 1 1 0.9\ngradient on 164\n' >"$W/hu.tf"
printf 'units value\nalpha 1300 0\nalpha 1800 0.9\ncolor 1300 0.8 0.6 0.4\ncolor 2250 1 1 0.9\ngradient on 164\n' >"$W/huv.tf"
run "render --tf in HU" "$P-render" "$W/hu.dcv" "$W/hu1.png" --tf "$W/hu.tf" --size $S --view 30,20
run "render --tf in stored values" "$P-render" "$W/hu.dcv" "$W/hu2.png" --tf "$W/huv.tf" --size $S --view 30,20
same "units HU = the stored values p - intercept" "$W/hu1.png" "$W/hu2.png"
"$P-render" --print-preset ct-bone-hu >"$W/cbhu.tf"
run "render --preset ct-bone on HU data" "$P-render" "$W/hu.dcv" "$W/hu3.png" --preset ct-bone --size $S --view 30,20
run "render --tf ct-bone-hu" "$P-render" "$W/hu.dcv" "$W/hu4.png" --tf "$W/cbhu.tf" --size $S --view 30,20
same "--preset ct-bone on a volume in HU is ct-bone-hu" "$W/hu3.png" "$W/hu4.png"
# a ramp along x (every 12-bit value band present): the HU preset and the fraction preset differ
perl -e 'for $z (0..39) { for $y (0..47) { print pack("S<*", map { int(4095 * $_ / 63) } 0..63) } }' >"$W/ramp.raw"
"$P-compress" "$W/ramp.raw" "$W/ramp.dcv" $RAW --quiet
"$P-compress" "$W/ramp.raw" "$W/ramphu.dcv" $RAW --rescale 1,-1000 --unit HU --quiet
run "render --preset ct-bone, ramp in HU" "$P-render" "$W/ramphu.dcv" "$W/hu5.png" --preset ct-bone --size $S --view 30,20
run "render --preset ct-bone, ramp without HU" "$P-render" "$W/ramp.dcv" "$W/hu6.png" --preset ct-bone --size $S --view 30,20
if cmp -s "$W/hu5.png" "$W/hu6.png"; then bad "ct-bone-hu should differ from the fraction preset"; else ok "the fraction preset where no HU is declared"; fi
# ---- views in patient space (docs/GEOMETRY.md) ---------------------------------------------------
# The same anatomy (the phantom with a bright block off to one side) stored three ways, as NRRD
# headers over raw data: A as it is (LPS, identity), B
# mirrored along x (direction -x, origin at the far end), C with x and y exchanged; and A declared
# in RAS. Every named view must give the same picture (to the rounding of the sample positions),
# and B without its frame must not (the frame is what turns the camera).
perl -e 'local $/; my @v = unpack("S<*", <STDIN>); my ($X, $Y, $Z) = (64, 48, 40);
    for my $z (4 .. 11) { for my $y (6 .. 13) { for my $x (6 .. 15) { $v[($z * $Y + $y) * $X + $x] = 4000 } } }
    open(my $a, ">", $ARGV[2]); print $a pack("S<*", @v); close($a);
    open(my $b, ">", $ARGV[0]); open(my $c, ">", $ARGV[1]);
    for my $z (0 .. $Z - 1) { for my $y (0 .. $Y - 1) {
        print $b pack("S<*", map { $v[($z * $Y + $y) * $X + ($X - 1 - $_)] } 0 .. $X - 1) } }
    for my $z (0 .. $Z - 1) { for my $x (0 .. $X - 1) {
        print $c pack("S<*", map { $v[($z * $Y + $_) * $X + $x] } 0 .. $Y - 1) } }' "$W/pb.raw" "$W/pc.raw" "$W/pa.raw" <"$W/p.raw"
nhdr() { # FILE SIZES SPACE DIRECTIONS ORIGIN
    printf 'NRRD0004\ntype: uint16\ndimension: 3\nsizes: %s\nendian: little\nencoding: raw\nspace: %s\n' "$2" "$3"
    printf 'space directions: %s\nspace origin: %s\ndata file: %s\n' "$4" "$5" "$1"
}
nhdr pa.raw "64 48 40" left-posterior-superior "(1,0,0) (0,1,0) (0,0,1)" "(0,0,0)" >"$W/pa.nhdr"
nhdr pb.raw "64 48 40" left-posterior-superior "(-1,0,0) (0,1,0) (0,0,1)" "(63,0,0)" >"$W/pb.nhdr"
nhdr pc.raw "48 64 40" left-posterior-superior "(0,1,0) (1,0,0) (0,0,1)" "(0,0,0)" >"$W/pc.nhdr"
nhdr pa.raw "64 48 40" right-anterior-superior "(-1,0,0) (0,-1,0) (0,0,1)" "(0,0,0)" >"$W/pr.nhdr"
for view in anterior left superior inferior 30,20; do
    for f in pa pb pc pr; do
        "$P-render" "$W/$f.nhdr" "$W/v-$f.png" --preset ct-bone --size $S --view $view --bits 12 2>"$W/err" ||
            bad "render $f --view $view: $(cat "$W/err")"
    done
    same "--view $view: RAS frame = the same LPS frame" "$W/v-pa.png" "$W/v-pr.png"
    close "--view $view: storage mirrored along x, same picture" "$W/v-pb.png" "$W/v-pa.png" 45
    close "--view $view: storage x and y exchanged, same picture" "$W/v-pc.png" "$W/v-pa.png" 45
done
"$P-render" "$W/pb.raw" "$W/v-pbraw.png" --preset ct-bone --size $S --view 30,20 $RAW
if "$P-compare" "$W/v-pbraw.png" "$W/v-pa.png" >"$W/cmp" 2>&1 && ge "$(key "$W/cmp" psnr_db)" 45; then
    bad "the mirrored storage without its frame should not give the same picture"
else
    ok "without its frame the mirrored storage is a mirrored picture (the frame turns the camera)"
fi
must_fail "--view anterior without a patient space" render "needs a file that says where the patient is" "$W/e.png" \
    "$P-render" "$W/p.dcv" "$W/e.png" --view anterior
# slices of the same anatomy in the three storages: axial, coronal and sagittal agree (near
# lossless coding: the storages' blocks differ); the sagittal index of the mirrored storage is 63 - i
for f in pa pb pc; do "$P-compress" "$W/$f.nhdr" "$W/$f.dcv" --bits 12 --scale 0.015625 --quiet; done
for spec in "axial:8:8:8" "coronal:10:10:10" "sagittal:20:43:20"; do
    IFS=: read -r plane ia ib ic <<<"$spec"
    "$P-slice" "$W/pa.dcv" "$W/sl-a.png" --axis $plane --index $ia &&
        "$P-slice" "$W/pb.dcv" "$W/sl-b.png" --axis $plane --index $ib &&
        "$P-slice" "$W/pc.dcv" "$W/sl-c.png" --axis $plane --index $ic || bad "slice --axis $plane"
    close "slice --axis $plane: mirrored storage, same picture" "$W/sl-b.png" "$W/sl-a.png" 45
    close "slice --axis $plane: x and y exchanged, same picture" "$W/sl-c.png" "$W/sl-a.png" 45
done
# storage A is LPS with identity axes: its axial slice (from the feet: +x = left on the right,
# +y = posterior down) is the storage z slice in raster order, its coronal slice (from the front:
# left on the right, superior up) the y slice seen along +y (x right, z up)
"$P-slice" "$W/pa.dcv" "$W/sl-ax.png" --axis axial --index 8
"$P-slice" "$W/pa.dcv" "$W/sl-z.png" --axis z --index 8
"$P-slice" "$W/pa.dcv" "$W/sl-co.png" --axis coronal --index 10
"$P-slice" "$W/pa.dcv" "$W/sl-y.png" --axis y --index 10
same "slice: axial of an identity LPS storage = its z slice" "$W/sl-ax.png" "$W/sl-z.png"
same "slice: coronal of an identity LPS storage = its y slice (z up)" "$W/sl-co.png" "$W/sl-y.png"
# square pixels: spacing 1,1,2 makes a y slice (Z - 1) * 2 + 1 = 79 rows high; --native-pixels 40
"$P-compress" "$W/p.raw" "$W/sp.dcv" $RAW --spacing 1,1,2 --quiet
"$P-slice" "$W/sp.dcv" "$W/sl-sq.png" --axis y --index 20
"$P-slice" "$W/sp.dcv" "$W/sl-na.png" --axis y --index 20 --native-pixels
if [ "$(od -An -tu1 -j20 -N4 "$W/sl-sq.png" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4 }')" = 79 ] &&
    [ "$(od -An -tu1 -j20 -N4 "$W/sl-na.png" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4 }')" = 40 ]; then
    ok "slices: square pixels by the spacing (79 rows), --native-pixels one per voxel (40)"
else
    bad "slices: heights $(od -An -tu1 -j16 -N8 "$W/sl-sq.png") / $(od -An -tu1 -j16 -N8 "$W/sl-na.png")"
fi
must_fail "slice --axis axial without a patient space" slice "need a file with a patient space" "$W/e.png" \
    "$P-slice" "$W/p.dcv" "$W/e.png" --axis axial --index 3

# --fit content: the box of the macro-blocks the transfer function shows (their index ranges),
# projected along the view, spans 0.9 of the image on its limiting side, centred. MIP shows every
# macro-block, so the box is the volume [0, 63] x [0, 47] x [0, 39] (spacing 1); at azimuth 0,
# elevation 0 the image's right is +x and its up +z (docs/RENDER.md), at 90,0 right is +y: the
# zoom (zoom 1: the volume's diagonal spans the smaller side) is worked out here.
for spec in "0,0 63 39" "90,0 47 39"; do
    read -r v ex ey <<<"$spec"
    "$P-render" "$W/p.dcv" "$W/fitz.png" --preset mip --size $S --view $v --stats >"$W/out" 2>"$W/err" || true
    want=$(awk -v ex="$ex" -v ey="$ey" -v s="$S" 'BEGIN {
        split(s, wh, "x"); sc = 0.9 * wh[1] / ex; if (0.9 * wh[2] / ey < sc) sc = 0.9 * wh[2] / ey
        m = wh[1] < wh[2] ? wh[1] : wh[2]; printf "%.6f", sc * sqrt(63 * 63 + 47 * 47 + 39 * 39) / m }')
    got=$(key "$W/out" zoom)
    if awk -v a="$got" -v b="$want" 'BEGIN { d = a - b; exit !(d < 1e-5 * b && d > -1e-5 * b) }' &&
        [ "$(key "$W/out" pan)" = "0,0" ]; then
        ok "--fit content, mip, view $v: zoom $got (worked out: $want), pan 0,0"
    else
        bad "--fit content, mip, view $v: zoom $got, pan $(key "$W/out" pan); worked out $want"
    fi
done
perl -e 'for $z (0..39) { for $y (0..47) { print pack("S<*", map { ($_ < 24 && $y < 20 && $z < 16) ? 3000 : 0 } 0..63) } }' >"$W/corner.raw"
"$P-compress" "$W/corner.raw" "$W/corner.dcv" $RAW --quiet
"$P-render" "$W/corner.dcv" "$W/fit3.png" --preset ct-bone --size $S --view 30,20 --fit volume --stats >"$W/fitv" 2>&1
"$P-render" "$W/corner.dcv" "$W/fit4.png" --preset ct-bone --size $S --view 30,20 --fit content --stats >"$W/fitc" 2>&1
"$P-render" "$W/corner.dcv" "$W/fit6.png" --preset ct-bone --size $S --view 30,20 >"$W/out" 2>&1
same "--fit content is the default" "$W/fit4.png" "$W/fit6.png"
if awk -v v="$(key "$W/fitv" samples)" -v c="$(key "$W/fitc" samples)" 'BEGIN { exit !(v > 0 && c > 2 * v) }'; then
    ok "--fit content: the corner block fills more of the picture ($(key "$W/fitc" samples) samples, $(key "$W/fitv" samples) framing the volume)"
else
    bad "--fit content: samples $(key "$W/fitc" samples) vs $(key "$W/fitv" samples)"
fi
# the corner block off the centre: panned so that it is in the middle (the pan is not 0)
if [ "$(key "$W/fitc" pan)" != "0,0" ] && [ "$(key "$W/fitv" pan)" = "0,0" ]; then
    ok "--fit content: pans to the block ($(key "$W/fitc" pan))"
else
    bad "--fit content: pan $(key "$W/fitc" pan), --fit volume's $(key "$W/fitv" pan)"
fi
# a turntable keeps one scale (its widest frame's): every frame's zoom is the smaller of the two
# single renders', and the frame that has it is that single render bit for bit
rm -f "$W"/fitt-*.png
"$P-render" "$W/corner.dcv" "$W/fitt.png" --preset ct-bone --size $S --view 30,20 --frames 2 --orbit 50 \
    --stats >"$W/fitt" 2>&1 || true
"$P-render" "$W/corner.dcv" "$W/fit5.png" --preset ct-bone --size $S --view 80,20 --stats >"$W/fit5" 2>&1 || true
z0=$(key "$W/fitc" zoom) z1=$(key "$W/fit5" zoom)
zt=$(grep '^zoom: ' "$W/fitt" | sed 's/.*: //' | sort -u)
if [ "$(echo "$zt" | wc -l)" = 1 ] && [ "$zt" = "$(printf '%s\n%s\n' "$z0" "$z1" | sort -g | head -n 1)" ]; then
    if awk -v a="$z0" -v b="$z1" 'BEGIN { exit !(a < b) }'; then f=0 single=$W/fit4.png; else f=1 single=$W/fit5.png; fi
    same "--fit content: a turntable keeps the smaller zoom ($zt of $z0, $z1); frame $f = its single render" \
        "$W/fitt-000$f.png" "$single"
else
    bad "--fit content turntable: zooms $(echo $zt) vs single renders $z0, $z1"
fi
must_fail "--fit bad" render "--fit" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --fit all

# volumes one voxel thick: an explicit refusal, never a black picture
"$P-phantom-raw" "$W/thin.raw" --dims 64x48x1
"$P-compress" "$W/thin.raw" "$W/thin.dcv" --dims 64x48x1 --type u16 --bits 12 --quiet
must_fail "one voxel thick along z" render "one voxel thick along z \\(64x48x1\\).*dctvol-slice" "$W/e.png" \
    "$P-render" "$W/thin.dcv" "$W/e.png" --preset ct-bone
must_fail "one voxel thick, raw input" render "one voxel thick along z" "$W/e.png" \
    "$P-render" "$W/thin.raw" "$W/e.png" --dims 64x48x1 --type u16 --bits 12
must_fail "units HU without a rescale" render "units HU needs" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --tf "$W/hu.tf"

# ---- exact skipping, options ---------------------------------------------------------------
for pr in phantom ct-bone-skin ct-bone; do
    "$P-render" "$W/p.dcv" "$W/skip.png" --preset $pr --size $S --view 30,20 --stats >"$W/s1" 2>"$W/err" || true
    "$P-render" "$W/p.dcv" "$W/noskip.png" --preset $pr --size $S --view 30,20 --no-skip --stats >"$W/s2" 2>"$W/err" || true
    same "--no-skip = skipping ($pr)" "$W/skip.png" "$W/noskip.png"
    if [ "$(key "$W/s2" mb_skipped)" = 0 ] && [ "$(key "$W/s2" blocks_skipped)" = 0 ]; then
        ok "--no-skip skips nothing ($pr)"
    else
        bad "--no-skip: mb_skipped $(key "$W/s2" mb_skipped), blocks_skipped $(key "$W/s2" blocks_skipped)"
    fi
done
run "--dc-approx 0,2" "$P-render" "$W/p.dcv" "$W/dc.png" --preset phantom --size $S --view 30,20 --dc-approx 0,2 --stats
if ge "$(key "$W/out" blocks_dc)" 1; then ok "--dc-approx approximates blocks ($(key "$W/out" blocks_dc))"; else bad "--dc-approx: blocks_dc $(key "$W/out" blocks_dc)"; fi
close "--dc-approx 0,2 vs exact" "$W/dc.png" "$W/phantom-float.png" 20
# sd is a bound in voxel units: from 2^24 on, every block qualifies (the renderer saturates it)
run "--dc-approx 511,1e9" "$P-render" "$W/p.dcv" "$W/dc9.png" --preset phantom --size $S --view 30,20 --dc-approx 511,1e9
run "--dc-approx 511,16777216" "$P-render" "$W/p.dcv" "$W/dc24.png" --preset phantom --size $S --view 30,20 --dc-approx 511,16777216
same "--dc-approx 511,1e9 = 511,2^24 (saturated bound)" "$W/dc9.png" "$W/dc24.png"
must_fail "--dc-approx 1,1e31" render "--dc-approx" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --dc-approx 1,1e31
run "--termination 1" "$P-render" "$W/p.dcv" "$W/term.png" --preset phantom --size $S --view 30,20 --termination 1
close "--termination 1 vs 0.98" "$W/term.png" "$W/phantom-float.png" 25
run "--jitter off" "$P-render" "$W/p.dcv" "$W/nojit.png" --preset phantom --size $S --view 30,20 --jitter off
run "--jitter on" "$P-render" "$W/p.dcv" "$W/jit.png" --preset phantom --size $S --view 30,20 --jitter on
same "--jitter off is the default at step 0.5" "$W/nojit.png" "$W/phantom-float.png"
run "--jitter auto --step 1" "$P-render" "$W/p.dcv" "$W/jauto.png" --preset phantom --size $S --view 30,20 --step 1 --jitter auto
run "--jitter on --step 1" "$P-render" "$W/p.dcv" "$W/jon1.png" --preset phantom --size $S --view 30,20 --step 1 --jitter on
same "--jitter auto is on at step 1" "$W/jauto.png" "$W/jon1.png"
close "--jitter off vs on" "$W/nojit.png" "$W/jit.png" 25
if "$P-compare" "$W/nojit.png" "$W/jit.png" >"$W/cmp" && [ "$(key "$W/cmp" psnr_db)" != inf ]; then
    ok "--jitter off changes the picture"
else
    bad "--jitter off ignored"
fi
run "view, zoom, pan, step" "$P-render" "$W/p.dcv" "$W/v.png" --preset ct-skin --size 120x90 --view -30,45,15 --zoom 1.5 --pan 10,-5 --step 0.7
run "--spacing 1,1,2" "$P-render" "$W/p.dcv" "$W/sp.png" --preset phantom --size $S --view 30,20 --spacing 1,1,2
if "$P-compare" "$W/sp.png" "$W/phantom-float.png" >"$W/cmp" && [ "$(key "$W/cmp" psnr_db)" != inf ]; then
    ok "--spacing changes the picture"
else
    bad "--spacing ignored"
fi
run "--background 255,255,255" "$P-render" "$W/p.dcv" "$W/bg.png" --preset phantom --size $S --view 30,20 --background 255,255,255
if "$P-compare" "$W/bg.png" "$W/phantom-float.png" >"$W/cmp" && [ "$(key "$W/cmp" max_abs_diff)" = 255 ]; then
    ok "--background fills the empty pixels"
else
    bad "--background"
fi
run "--alpha writes RGBA" "$P-render" "$W/p.dcv" "$W/a.png" --preset phantom --size $S --view 30,20 --alpha
if [ "$(od -An -tu1 -j25 -N1 "$W/a.png" | tr -d ' ')" = 6 ]; then ok "--alpha: PNG colour type 6"; else bad "--alpha: PNG colour type"; fi
if [ "$(od -An -tu1 -j25 -N1 "$W/v0.png" | tr -d ' ')" = 2 ]; then ok "default: PNG colour type 2 (RGB)"; else bad "default: PNG colour type"; fi

# Other types: u8 and i16 phantoms, compressed and original.
for spec in "u8 8" "i16 12"; do
    read -r ty bi <<<"$spec"
    "$P-phantom-raw" "$W/q.raw" --dims 40x40x33 --type $ty --bits $bi
    "$P-compress" "$W/q.raw" "$W/q.dcv" --dims 40x40x33 --type $ty --bits $bi --scale 0.25 --quiet
    run "$ty/$bi .dcv" "$P-render" "$W/q.dcv" "$W/q1.png" --preset phantom --size 64x64 --view 20,30 --fit volume
    run "$ty/$bi raw" "$P-render" "$W/q.raw" "$W/q2.png" --dims 40x40x33 --type $ty --bits $bi --preset phantom --size 64x64 --view 20,30
    close "$ty/$bi: .dcv vs original" "$W/q1.png" "$W/q2.png" 20
done

# NRRD with raw little-endian data is the same original.
{ printf 'NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 64 48 40\nencoding: raw\nendian: little\n\n'
  cat "$W/p.raw"; } >"$W/p.nrrd"
run "NRRD input" "$P-render" "$W/p.nrrd" "$W/n.png" --bits 12 --preset phantom --size $S --view 30,20
same "NRRD input = raw input" "$W/n.png" "$W/phantom-float-raw.png"

# ---- --stats ------------------------------------------------------------------------------------
run "--stats" "$P-render" "$W/p.dcv" "$W/st.png" --preset ct-bone-skin --size $S --view 30,20 --tile 50x50 --stats
missing=""
for k in time_ms mb_total mb_read mb_rendered mb_skipped mb_culled blocks_idct blocks_dc blocks_skipped \
    samples bytes_read renderer_bytes decoder_bytes tile_bytes memory_bytes; do
    if ! grep -Eq "^$k: [0-9.]+$" "$W/out"; then missing="$missing $k"; fi
done
if [ -z "$missing" ]; then ok "--stats keys"; else bad "--stats lacks:$missing"; fi
if [ "$(key "$W/out" tile_bytes)" = $((50 * 50 * 8)) ] && [ "$(key "$W/out" mb_total)" = 12 ] &&
    [ "$(key "$W/out" tiles)" = 4 ]; then
    ok "--stats: tile buffer 50x50x8 bytes, 12 macro-blocks, 4 tiles"
else
    bad "--stats: tile_bytes $(key "$W/out" tile_bytes), mb_total $(key "$W/out" mb_total), tiles $(key "$W/out" tiles)"
fi
# the tool's own states, one renderer + decoder per worker when there are
# several, the tile and the cache
th=$(key "$W/out" threads)
if [ "$th" -le 1 ]; then th=0; fi
if [ "$(key "$W/out" memory_bytes)" = $(( (1 + th) * ($(key "$W/out" renderer_bytes) + $(key "$W/out" decoder_bytes)) + \
        $(key "$W/out" tile_bytes) + $(key "$W/out" cache_bytes) )) ]; then
    ok "--stats: memory_bytes is the sum"
else
    bad "--stats: memory_bytes"
fi
if ge "$(key "$W/out" samples)" 1 && ge "$(key "$W/out" bytes_read)" 1 && ge "$(key "$W/out" mb_rendered)" 1; then
    ok "--stats: samples, bytes read and macro-blocks rendered counted"
else
    bad "--stats: nothing counted"
fi
run "--stats of the original" "$P-render" "$W/p.raw" "$W/st.png" $RAW --preset mip --size $S --stats
if [ "$(key "$W/out" decoder_bytes)" = 0 ] && [ "$(key "$W/out" input)" = raw ]; then ok "--stats: no decoder for the original"; else bad "--stats: raw decoder_bytes"; fi

# ---- --tf files -------------------------------------------------------------------------------
# (the MRI presets on a .dcv follow the file's histogram, tested above: their copies on the raw)
for pr in $presets; do
    "$P-render" --print-preset $pr >"$W/$pr.tf"
    case $pr in
    mri-*)
        "$P-render" "$W/p.raw" "$W/tf.png" $RAW --tf "$W/$pr.tf" --size $S --view 30,20 2>"$W/err" || true
        same "--tf copy of --preset $pr (raw input)" "$W/tf.png" "$W/$pr-float-raw.png" ;;
    *)
        "$P-render" "$W/p.dcv" "$W/tf.png" --tf "$W/$pr.tf" --size $S --view 30,20 2>"$W/err" || true
        same "--tf copy of --preset $pr" "$W/tf.png" "$W/$pr-float.png" ;;
    esac
done
cat >"$W/good.tf" <<'EOF'
# a transfer function in voxel values (12-bit phantom: skull 4095, brain 819)
mode composite

alpha 1000  0      # below: transparent
alpha 1100  0.7
alpha 1400  0.7
alpha 1500  0
alpha 3500  0
alpha 3900  0.1
color 1000 1 0.5 0.2
colour 3900 0.6 0.8 1
gradient on 200
shading on
ambient 0.2
diffuse 0.6
specular 0.4
shininess 30
light 0 0 1
light -1 1 1
EOF
printf 'alpha 1000 0\r\nalpha 1100 0.7\r\n' >"$W/crlf.tf"
run "--tf good file" "$P-render" "$W/p.dcv" "$W/tf1.png" --tf "$W/good.tf" --size $S --view 30,20
run "--tf CRLF file" "$P-render" "$W/p.dcv" "$W/tf2.png" --tf "$W/crlf.tf" --size $S
sed 's/^light 0 0 1$/light 0 0 -1/' "$W/good.tf" >"$W/back.tf"
printf 'two-sided on\n' | cat "$W/back.tf" - >"$W/back2.tf"
run "--tf lit from behind" "$P-render" "$W/p.dcv" "$W/back1.png" --tf "$W/back.tf" --size $S --view 30,20
run "--tf two-sided on" "$P-render" "$W/p.dcv" "$W/back2.png" --tf "$W/back2.tf" --size $S --view 30,20
if "$P-compare" "$W/back1.png" "$W/back2.png" >"$W/cmp" && [ "$(key "$W/cmp" psnr_db)" != inf ]; then
    ok "two-sided on changes the picture"
else
    bad "two-sided on ignored"
fi
printf 'mode mip\nmip-window 500 3000\n' >"$W/mip.tf"
run "--tf mip with window" "$P-render" "$W/p.dcv" "$W/tf3.png" --tf "$W/mip.tf" --size $S --view 30,20
if "$P-compare" "$W/tf3.png" "$W/mip-float.png" >"$W/cmp" && [ "$(key "$W/cmp" psnr_db)" != inf ]; then
    ok "mip-window changes the picture"
else
    bad "mip-window ignored"
fi

# bad_tf NAME LINE PATTERN TEXT: --tf with TEXT fails naming line LINE.
bad_tf() {
    printf '%b' "$4" >"$W/bad.tf"
    must_fail "--tf: $1" render "bad.tf: line $2: .*$3" "$W/e.png" \
        "$P-render" "$W/p.dcv" "$W/e.png" --tf "$W/bad.tf" --size $S
}
bad_tf "bad number" 3 "expected a number" 'alpha 0 0\n# comment\nalpha 1x 1\n'
bad_tf "opacity over 1" 2 "outside 0..1" 'alpha 0 0\nalpha 10 1.5\n'
bad_tf "values not increasing" 4 "must increase" 'alpha 0 0\n\nalpha 10 1\nalpha 10 0\n'
bad_tf "unknown keyword" 2 "unknown keyword \"opacity\"" 'alpha 0 0\nopacity 1 1\n'
bad_tf "missing field" 1 "color takes VALUE R G B" 'color 0 1 1\nalpha 0 1\n'
bad_tf "no alpha point" 3 "no alpha point" '# nothing\nshading off\n'
bad_tf "duplicate keyword" 3 "given twice \\(first on line 1\\)" 'shading on\nalpha 0 1\nshading off\n'
bad_tf "units after a value" 2 "units must come before" 'alpha 0 1\nunits fraction\n'
bad_tf "control byte" 2 "unexpected byte 0x00" 'alpha 0 1\nalpha 5\0 1\n'
bad_tf "nan" 1 "expected a number" 'alpha nan 1\n'
bad_tf "hex number" 1 "expected a number" 'alpha 0x10 1\n'
bad_tf "zero light" 2 "must not be zero" 'alpha 0 1\nlight 0 0 0\n'
bad_tf "five lights" 6 "more than 4 light" 'alpha 0 1\nlight 0 0 1\nlight 0 0 1\nlight 0 0 1\nlight 0 0 1\nlight 0 0 1\n'
bad_tf "33 alpha points" 33 "more than 32 alpha" "$(for i in $(seq 1 33); do printf 'alpha %d 0.5\\n' "$i"; done)"
bad_tf "empty mip window" 2 "LO must be below HI" 'mode mip\nmip-window 7 7\n'
bad_tf "mode" 1 "composite or mip" 'mode xray\n'
bad_tf "two-sided" 2 "two-sided: expected on or off" 'alpha 0 1\ntwo-sided yes\n'
bad_tf "two-sided twice" 3 "given twice" 'two-sided on\nalpha 0 1\ntwo-sided off\n'
head -c 2000000 /dev/zero >"$W/big.tf"
must_fail "--tf: file too large" render "big.tf: longer than" "$W/e.png" \
    "$P-render" "$W/p.dcv" "$W/e.png" --tf "$W/big.tf"
must_fail "--tf: missing file" render "nothing.tf: cannot open" "$W/e.png" \
    "$P-render" "$W/p.dcv" "$W/e.png" --tf "$W/nothing.tf"

# ---- errors -----------------------------------------------------------------------------------
must_fail "missing input" render "nothing.dcv: cannot open" "$W/e.png" \
    "$P-render" "$W/nothing.dcv" "$W/e.png"
must_fail "bad --view" render "--view" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --view 30
must_fail "bad --view (text)" render "--view" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --view 30,north
must_fail "bad --view (4 angles)" render "--view" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --view 1,2,3,4
must_fail "--size 0x0" render "--size" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --size 0x0
must_fail "--size 100x" render "--size" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --size 100x
must_fail "--size too large" render "--size" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --size 16385x10
must_fail "--tile 0x8" render "--tile" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --tile 0x8
must_fail "--zoom 0" render "--zoom" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --zoom 0
must_fail "--step -1" render "--step" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --step -1
must_fail "--jitter maybe" render "--jitter" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --jitter maybe
must_fail "--termination 0" render "--termination" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --termination 0
must_fail "--dc-approx 1" render "--dc-approx" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --dc-approx 1
must_fail "--dc-approx 600,1" render "--dc-approx" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --dc-approx 600,1
must_fail "unknown preset" render "no preset \"bone\"" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --preset bone
must_fail "--preset and --tf" render "--tf" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --preset mip --tf "$W/good.tf"
must_fail "--fixed and --float" render "--float" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --fixed --float
must_fail "unknown option" render "--frobnicate" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --frobnicate
must_fail "raw without --dims" render "needs --dims and --type" "$W/e.png" "$P-render" "$W/p.raw" "$W/e.png"
must_fail "raw of the wrong size" render "is 245760 bytes, .* needs 251904" "$W/e.png" \
    "$P-render" "$W/p.raw" "$W/e.png" --dims 64x48x41 --type u16
must_fail "--dims with a .dcv" render "is a .dcv file" "$W/e.png" "$P-render" "$W/p.dcv" "$W/e.png" --dims $D
must_fail "--bits over the type" render "--bits" "$W/e.png" "$P-render" "$W/p.raw" "$W/e.png" --dims $D --type u8 --bits 12
{ printf 'NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 64 48 40\nencoding: gzip\n\n'
  gzip -c "$W/p.raw"; } >"$W/g.nrrd"
must_fail "gzip NRRD" render "g.nrrd: only raw little-endian" "$W/e.png" "$P-render" "$W/g.nrrd" "$W/e.png"
must_fail "output directory missing" render "cannot create" - \
    "$P-render" "$W/p.dcv" "$W/no/such/dir/e.png"
size=$(wc -c <"$W/p.dcv")
head -c $((size / 2)) "$W/p.dcv" >"$W/trunc.dcv"
must_fail "truncated .dcv" render "trunc.dcv: " "$W/e.png" "$P-render" "$W/trunc.dcv" "$W/e.png" --preset phantom
must_fail "--threads 2: truncated .dcv" render "trunc.dcv: " "$W/e.png" "$P-render" "$W/trunc.dcv" "$W/e.png" \
    --preset phantom --threads 2
must_fail "--frames 3: truncated .dcv" render "trunc.dcv: " "$W/e-0000.png" "$P-render" "$W/trunc.dcv" "$W/e.png" \
    --preset phantom --frames 3 --threads 3
echo keep >"$W/keep.png"
"$P-render" "$W/trunc.dcv" "$W/keep.png" 2>/dev/null || true
if [ "$(cat "$W/keep.png")" = keep ]; then ok "failed run keeps the old output"; else bad "failed run clobbered the old output"; fi

# ---- dctvol-compare -------------------------------------------------------------------------
run "compare: identical" "$P-compare" "$W/v0.png" "$W/v0.png"
if [ "$(tail -n 1 "$W/out")" = "psnr_db: inf" ] && [ "$(key "$W/out" pixels_differing)" = 0 ]; then
    ok "compare: identical gives psnr_db: inf, last"
else
    bad "compare: identical"
fi
run "compare: different" "$P-compare" "$W/phantom-float.png" "$W/mip-float.png"
if tail -n 1 "$W/out" | grep -Eq '^psnr_db: [0-9]+\.[0-9][0-9]$'; then ok "compare: psnr_db last, in dB"; else bad "compare: last line"; fi
"$P-slice" "$W/p.dcv" "$W/grey.png" --axis z --index 20
run "compare: grey PNGs" "$P-compare" "$W/grey.png" "$W/grey.png"
run "compare: RGBA PNGs" "$P-compare" "$W/a.png" "$W/a.png"
must_fail "compare: --min-psnr not met" compare "below --min-psnr" - \
    "$P-compare" "$W/phantom-float.png" "$W/mip-float.png" --min-psnr 60
must_fail "compare: size mismatch" compare "is 64x48, but .* is 96x80" - \
    "$P-compare" "$W/v0.png" "$W/grey.png"
must_fail "compare: not a PNG" compare "p.dcv: not a PNG" - "$P-compare" "$W/v0.png" "$W/p.dcv"
must_fail "compare: missing file" compare "nothing.png: cannot open" - "$P-compare" "$W/nothing.png" "$W/v0.png"
head -c 100 "$W/v0.png" >"$W/cut.png"
must_fail "compare: truncated PNG" compare "cut.png: PNG" - "$P-compare" "$W/v0.png" "$W/cut.png"
must_fail "compare: one file" compare "two PNG" - "$P-compare" "$W/v0.png"

test_end
