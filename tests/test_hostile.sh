#!/usr/bin/env bash
# tests/test_hostile.sh - hostile input round 2 (issue 13): the readers around the format.
#
# Run from the repository root after `make tools`:   bash tests/test_hostile.sh
# BIN=dir selects another directory of tool binaries (default build).
#
# Headers that name files outside their folder (absolute, "..", a symbolic link), devices and
# FIFOs as data files, endless skips, gzip that is not gzip or has bytes after it, terminal
# escapes in header fields. Every case must end (each command runs under `timeout 20`) with a
# non-zero exit, exactly one line on stderr naming the tool and matching what went wrong, no
# byte of the named file in any output, and no output or temporary file left behind. The policy
# these cases test is written in docs/LIMITS.md ("Paths that input files name").
set -eu

BIN=${BIN:-build}
P="$BIN/dctvol"
for t in compress decompress render phantom-raw; do
    if [ ! -x "$P-$t" ]; then
        echo "test_hostile.sh: $P-$t missing (run make tools first)" >&2
        exit 2
    fi
done
# shellcheck source=tests/common.sh
. "$(dirname "$0")/common.sh"
test_begin hostile

# refused NAME TOOL PATTERN OUTPUT CMD...: within 20 s, a non-zero exit (not a timeout or a
# signal), one line on stderr "dctvol-TOOL: ..." matching PATTERN (grep -E), OUTPUT absent and
# no temporary file beside it.
refused() {
    local name=$1 tool=$2 pattern=$3 output=$4 rc=0
    shift 4
    rm -f "$output"
    timeout 20 "$@" >"$W/out" 2>"$W/err" </dev/null || rc=$?
    if [ "$rc" -eq 0 ]; then bad "$name: exit status 0"; return; fi
    if [ "$rc" -eq 124 ]; then bad "$name: still running after 20 s"; return; fi
    if [ "$rc" -gt 128 ]; then bad "$name: killed by signal $((rc - 128))"; return; fi
    if [ "$(wc -l <"$W/err")" -ne 1 ]; then bad "$name: stderr is not one line"; return; fi
    if ! grep -q "^dctvol-$tool: " "$W/err"; then bad "$name: message format"; return; fi
    if ! grep -Eq -- "$pattern" "$W/err"; then bad "$name: message lacks /$pattern/"; return; fi
    if [ -e "$output" ]; then bad "$name: $output left behind"; return; fi
    for tmp in "$(dirname "$output")/.$(basename "$output")".*; do
        if [ -e "$tmp" ]; then bad "$name: temporary file $tmp left behind"; return; fi
    done
    ok "$name"
}

nrrd() { # sizes encoding [more lines...]: a NRRD header for uint8 data
    printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: %s\nendian: little\nencoding: %s\n' "$1" "$2"
    shift 2
    for l in "$@"; do printf '%s\n' "$l"; done
}

mkdir -p "$W/h" "$W/other"
# a secret outside the header's folder (65 bytes; byte skip -1 takes the last 64) that must never
# reach an output
printf 'SECRET-0123456789abcdefSECRET-0123456789abcdefSECRET-0123456789ab' >"$W/other/secret"
head -c 512 /dev/urandom >"$W/h/ok.raw"

# ---- paths named by headers -------------------------------------------------------------
nrrd "8 8 1" raw "data file: $W/other/secret" "byte skip: -1" >"$W/h/abs.nhdr"
refused "NRRD data file: an absolute name" compress "data file .*outside the header's folder .*absolute" \
    "$W/o.dcv" "$P-compress" "$W/h/abs.nhdr" "$W/o.dcv" --scale 0.015625
refused "the same through dctvol-render" render "outside the header's folder" \
    "$W/o.png" "$P-render" "$W/h/abs.nhdr" "$W/o.png" --size 16x16
nrrd "8 8 1" raw "data file: ../other/secret" "byte skip: -1" >"$W/h/up.nhdr"
refused "NRRD data file: ../" compress "outside the header's folder .*\.\." "$W/o.dcv" \
    "$P-compress" "$W/h/up.nhdr" "$W/o.dcv" --scale 0.015625
nrrd "8 8 1" raw "data file: sub/../../other/secret" "byte skip: -1" >"$W/h/up2.nhdr"
refused "NRRD data file: a .. in the middle" compress "outside the header's folder" "$W/o.dcv" \
    "$P-compress" "$W/h/up2.nhdr" "$W/o.dcv" --scale 0.015625
ln -s "$W/other/secret" "$W/h/link"
nrrd "8 8 1" raw "data file: link" "byte skip: -1" >"$W/h/link.nhdr"
refused "NRRD data file: a symbolic link out of the folder" compress "outside the header's folder .*symbolic link" \
    "$W/o.dcv" "$P-compress" "$W/h/link.nhdr" "$W/o.dcv" --scale 0.015625
ln -s "$W/other" "$W/h/dirlink"
nrrd "8 8 1" raw "data file: dirlink/secret" "byte skip: -1" >"$W/h/dirlink.nhdr"
refused "NRRD data file: through a linked folder" compress "outside the header's folder" \
    "$W/o.dcv" "$P-compress" "$W/h/dirlink.nhdr" "$W/o.dcv" --scale 0.015625
printf 'ObjectType = Image\nNDims = 3\nDimSize = 8 8 1\nElementType = MET_UCHAR\nElementDataFile = %s\n' \
    "$W/other/secret" >"$W/h/abs.mhd"
refused "MetaImage ElementDataFile: an absolute name" compress "ElementDataFile .*outside the header's folder" \
    "$W/o.dcv" "$P-compress" "$W/h/abs.mhd" "$W/o.dcv" --scale 0.015625
# inside the folder, and anywhere with --any-data-file (the user's own header): read
nrrd "8 8 8" raw "data file: ok.raw" >"$W/h/in.nhdr"
if "$P-compress" "$W/h/in.nhdr" "$W/in.dcv" --quiet 2>"$W/err"; then ok "NRRD data file inside the folder is read"; else bad "data file inside"; fi
if "$P-compress" "$W/h/abs.nhdr" "$W/any.dcv" --scale 0.015625 --any-data-file --quiet 2>"$W/err" &&
    "$P-decompress" "$W/any.dcv" "$W/any.raw" 2>>"$W/err" && tail -c 64 "$W/other/secret" | cmp -s "$W/any.raw" -; then
    ok "--any-data-file: the absolute name is read (the user's choice)"
else
    bad "--any-data-file"
fi
for f in "$W"/*.dcv "$W"/*.png; do
    [ -e "$f" ] || continue
    case $f in */any.dcv) continue ;; esac
    if grep -q SECRET "$f"; then bad "a refused run wrote the secret into $f"; fi
done

# ---- devices, FIFOs, endless skips --------------------------------------------------------
nrrd "8 8 1" raw "data file: /dev/zero" "line skip: 1" >"$W/h/zero.nhdr"
refused "data file /dev/zero + line skip (--any-data-file)" compress "/dev/zero: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/zero.nhdr" "$W/o.dcv" --any-data-file
nrrd "8 8 1" gzip "data file: /dev/zero" "byte skip: 9223372036854775807" >"$W/h/zgz.nhdr"
refused "gzip data file /dev/zero + a huge byte skip (--any-data-file)" compress "not a regular file|skips" \
    "$W/o.dcv" "$P-compress" "$W/h/zgz.nhdr" "$W/o.dcv" --any-data-file
ln -s /dev/zero "$W/h/zero"
nrrd "8 8 1" raw "data file: zero" "line skip: 1" >"$W/h/zero2.nhdr"
refused "data file: a link to /dev/zero in the folder" compress "is not a regular file|outside" \
    "$W/o.dcv" "$P-compress" "$W/h/zero2.nhdr" "$W/o.dcv"
mkfifo "$W/h/fifo"
nrrd "8 8 1" raw "data file: fifo" >"$W/h/fifo.nhdr"
refused "data file: a FIFO (no writer: must not block)" compress "fifo: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/fifo.nhdr" "$W/o.dcv"
nrrd "8 8 1" raw "data file: fifo" "line skip: 2" >"$W/h/fifo2.nhdr"
refused "data file: a FIFO with line skip" compress "fifo: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/fifo2.nhdr" "$W/o.dcv"
nrrd "8 8 1" gzip "data file: fifo" >"$W/h/fifo3.nhdr"
refused "data file: a FIFO, gzip" compress "fifo: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/fifo3.nhdr" "$W/o.dcv"
mkdir "$W/h/adir"
nrrd "8 8 1" raw "data file: adir" >"$W/h/dir.nhdr"
refused "data file: a directory" compress "adir: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/dir.nhdr" "$W/o.dcv"
# a NIfTI pair whose .img is a FIFO: the header is fine, the image must not block
perl -e 'my $h = pack("l<", 348) . ("\0" x 36) . pack("s<8", 3, 8, 8, 1, 1, 1, 1, 1) . ("\0" x 14) .
    pack("s<s<s<", 2, 8, 0) . pack("f<8", 1, 1, 1, 1, 0, 0, 0, 0) . pack("f<", 0) . pack("f<f<", 1, 0);
    $h .= "\0" x (344 - length($h)); $h .= "ni1\0"; print $h' >"$W/h/pair.hdr"
mkfifo "$W/h/pair.img"
refused "NIfTI pair: the .img a FIFO" compress "pair.img: is not a regular file" \
    "$W/o.dcv" "$P-compress" "$W/h/pair.hdr" "$W/o.dcv"

# ---- gzip ---------------------------------------------------------------------------------------
head -c 64 /dev/urandom >"$W/h/v.raw"
{ nrrd "8 8 1" gzip; echo; cat "$W/h/v.raw"; } >"$W/h/notgz.nrrd"
refused "encoding gzip, data not gzip" compress "not gzip" "$W/o.dcv" \
    "$P-compress" "$W/h/notgz.nrrd" "$W/o.dcv"
{ nrrd "8 8 1" gzip; echo; gzip -c "$W/h/v.raw"; printf 'trailing junk'; } >"$W/h/junk.nrrd"
refused "bytes after the gzip member" compress "after the gzip data" "$W/o.dcv" \
    "$P-compress" "$W/h/junk.nrrd" "$W/o.dcv"
{ nrrd "8 8 1" gzip; echo; gzip -c "$W/h/v.raw"; gzip -c "$W/h/v.raw"; } >"$W/h/long.nrrd"
refused "gzip data longer than the volume" compress "longer than the volume" "$W/o.dcv" \
    "$P-compress" "$W/h/long.nrrd" "$W/o.dcv"
{ nrrd "8 8 1" gzip; echo; head -c 32 "$W/h/v.raw" | gzip -c; tail -c 32 "$W/h/v.raw" | gzip -c; } >"$W/h/two.nrrd"
{ nrrd "8 8 1" gzip; echo; gzip -c "$W/h/v.raw"; } >"$W/h/one.nrrd"
if "$P-compress" "$W/h/two.nrrd" "$W/two.dcv" --quiet 2>"$W/err" && "$P-compress" "$W/h/one.nrrd" "$W/one.dcv" --quiet &&
    cmp -s "$W/two.dcv" "$W/one.dcv"; then
    ok "two gzip members in a row = one (as gzip -d reads them)"
else
    bad "two gzip members"
fi
{ nrrd "8 8 1" gzip; echo; gzip -c "$W/h/v.raw" | head -c 30; } >"$W/h/cut.nrrd"
refused "gzip data cut short" compress "ends before the volume" "$W/o.dcv" \
    "$P-compress" "$W/h/cut.nrrd" "$W/o.dcv"
# a gzip bomb with a byte skip: refused before decompressing it
head -c 20000000 /dev/zero | gzip -c >"$W/h/bomb.gz"
nrrd "8 8 1" gzip "data file: bomb.gz" "byte skip: 19999000" >"$W/h/bomb.nhdr"
refused "gzip byte skip far beyond the volume" compress "skips 19999000 bytes" "$W/o.dcv" \
    "$P-compress" "$W/h/bomb.nhdr" "$W/o.dcv"

# ---- terminal escapes in header fields ------------------------------------------------------------
printf 'NRRD0004\ntype: \033]0;owned\007\033[2J\302\233x\ndimension: 3\n' >"$W/h/esc.nrrd"
refused "escapes in NRRD type" compress "NRRD type" "$W/o.dcv" "$P-compress" "$W/h/esc.nrrd" "$W/o.dcv"
if LC_ALL=C grep -q "$(printf '\033')" "$W/err" || LC_ALL=C grep -q "$(printf '\007')" "$W/err" ||
    LC_ALL=C grep -q "$(printf '\302\233')" "$W/err"; then
    bad "the message carries the escapes"
else
    ok "the message has no ESC, BEL or C1 byte: $(cat "$W/err")"
fi
nrrd "8 8 1" raw "data file: $(printf 'x\033[31mred')" >"$W/h/escname.nhdr"
refused "escapes in the data file name" compress "cannot open" "$W/o.dcv" "$P-compress" "$W/h/escname.nhdr" "$W/o.dcv"
if LC_ALL=C grep -q "$(printf '\033')" "$W/err"; then bad "the message carries ESC"; else ok "no ESC in the data file name's message"; fi

# ---- an index entry that lies about its range (CRC recomputed) ------------------------------------
"$P-phantom-raw" "$W/ph.raw" --dims 40x40x40
"$P-compress" "$W/ph.raw" "$W/ph.dcv" --dims 40x40x40 --type u16 --bits 12 --quiet
if "$P-info" "$W/ph.dcv" --check --summary >"$W/out" 2>"$W/err" && grep -q "to the value ranges their index entries state" "$W/out"; then
    ok "info --check: an honest file passes"
else
    bad "info --check on an honest file"
fi
H=$("$P-info" "$W/ph.dcv" --summary | sed -n 's/.*header+tables 0 (\([0-9]*\) bytes).*/\1/p')
# (inwards: a narrower range than the truth, inside the value range, so only decoding can tell)
for lie in "vmax -1" "vmin 1"; do
    read -r field delta <<<"$lie"
    cp "$W/ph.dcv" "$W/lie.dcv"
    perl -MCompress::Zlib -e '
        my ($f, $h, $field, $d) = @ARGV; open(my $fh, "+<:raw", $f) or die; seek($fh, $h + 48, 0); read($fh, my $e, 48);
        my ($vmin, $vmax) = unpack("l<l<", substr($e, 32, 8));
        if ($field eq "vmax") { $vmax += $d } else { $vmin += $d }
        substr($e, 32, 8) = pack("l<l<", $vmin, $vmax); substr($e, 44, 4) = pack("V", crc32(substr($e, 0, 44)));
        seek($fh, $h + 48, 0); print $fh $e; close $fh' "$W/lie.dcv" "$H" "$field" "$delta"
    refused "info --check: entry 1 lies ($field $delta, CRC recomputed)" info "macro-block 1: its index entry says values" \
        "$W/o.txt" "$P-info" "$W/lie.dcv" --check
done

# ---- render work bounded by the image and the voxel counts, not the spacing -----------------------
# (issue 13: spacing 4e-8,1,1 on 33x20x7 took 83 s and 13.3 G samples at 48x48.) At most
# 16 (max dims - 1) / step + 5 samples a pixel (docs/RENDER.md section 1, "Work"): here
# 48 x 48 x 1029.
# The tools no longer write such spacings, a crafted file still has them: the header's spacing
# (offset 36, docs/FORMAT.md section 2) and CRC (252) are rewritten here.
head -c $((33 * 20 * 7 * 2)) /dev/urandom >"$W/thin.raw"
"$P-compress" "$W/thin.raw" "$W/thin1.dcv" --dims 33x20x7 --type u16 --quiet
for sp in 4e-8,1,1 1,4e-8,1 1,1,1e-7 1e-7,1e-7,1 2e-8,1,1; do
    cp "$W/thin1.dcv" "$W/thin.dcv"
    perl -MCompress::Zlib -e '
        my ($f, @s) = @ARGV; open(my $fh, "+<:raw", $f) or die; read($fh, my $h, 256);
        substr($h, 36, 12) = pack("f<f<f<", @s); substr($h, 252, 4) = pack("V", crc32(substr($h, 0, 252)));
        seek($fh, 0, 0); print $fh $h; close $fh' "$W/thin.dcv" $(echo $sp | tr , ' ')
    for fit in volume content; do
        rc=0
        timeout 20 "$P-render" "$W/thin.dcv" "$W/thin.png" --preset mip --size 48x48 --view 0,0 --pan 0.5,0 \
            --fit $fit --stats >"$W/out" 2>"$W/err" || rc=$?
        n=$(sed -n 's/^samples: //p' "$W/out")
        if [ "$rc" = 0 ] && [ -n "$n" ] && [ "$n" -le $((48 * 48 * 1029)) ]; then
            ok "spacing $sp, --fit $fit: $n samples <= 48 x 48 x 1029"
        elif [ "$rc" = 1 ] && [ "$(wc -l <"$W/err")" = 1 ] && grep -q "rejects the view" "$W/err"; then
            # a view along the thin axis: one step would cross more than 2^14 voxels of it
            ok "spacing $sp, --fit $fit: refused at once ($(cut -c1-60 "$W/err")...)"
        else
            bad "spacing $sp, --fit $fit: exit $rc, ${n:-?} samples"
        fi
    done
done

# A crafted file whose spacings are 1e6 apart (beyond the tools' 1e4) still renders from every side.
cp "$W/thin1.dcv" "$W/r6.dcv"
perl -MCompress::Zlib -e '
    my ($f, @s) = @ARGV; open(my $fh, "+<:raw", $f) or die; read($fh, my $h, 256);
    substr($h, 36, 12) = pack("f<f<f<", @s); substr($h, 252, 4) = pack("V", crc32(substr($h, 0, 252)));
    seek($fh, 0, 0); print $fh $h; close $fh' "$W/r6.dcv" 1e-3 1 1e3
r=ok
for view in 0,0 30,20 90,0 0,90 45,45 45,-45 135,30; do
    timeout 20 "$P-render" "$W/r6.dcv" "$W/r6.png" --size 32x32 --view $view >/dev/null 2>"$W/err" || r="--view $view failed"
done
if [ "$r" = ok ]; then ok "crafted spacings 1e-3, 1, 1e3 (ratio 1e6): rendered at 7 views"; else bad "ratio 1e6: $r"; fi

# ---- spacings: one rule (1e-12 .. 1e12, decimal notation) where the value enters -------------------
head -c 512 /dev/urandom >"$W/h/sp.raw"
for v in 1e-40 1e29 1e-50 0x1p3 inf 1e-13; do
    nrrd "8 8 8" raw "spacings: 1 $v 1" "data file: sp.raw" >"$W/h/sp.nhdr"
    refused "NRRD spacings 1 $v 1" compress "bad NRRD spacings" "$W/o.dcv" "$P-compress" "$W/h/sp.nhdr" "$W/o.dcv"
done
nrrd "8 8 8" raw "space: RAS" "space directions: (1,0,0) (0,0,0) (0,0,1)" "data file: sp.raw" >"$W/h/sd.nhdr"
refused "NRRD space directions with a zero vector" compress "bad NRRD space directions" "$W/o.dcv" \
    "$P-compress" "$W/h/sd.nhdr" "$W/o.dcv"
nrrd "8 8 8" raw "space: RAS" "space directions: (0x1p3,0,0) (0,1,0) (0,0,1)" "data file: sp.raw" >"$W/h/sdx.nhdr"
refused "NRRD space directions in hex" compress "bad NRRD space directions" "$W/o.dcv" \
    "$P-compress" "$W/h/sdx.nhdr" "$W/o.dcv"
printf 'ObjectType = Image\nNDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\nElementSpacing = 1 1e-13 1\nElementDataFile = sp.raw\n' \
    >"$W/h/sp.mhd"
refused "MetaImage ElementSpacing 1e-13" compress "bad MetaImage ElementSpacing" "$W/o.dcv" \
    "$P-compress" "$W/h/sp.mhd" "$W/o.dcv"
for v in 0x1p3,1,1 1e13,1,1 1,1,1e-13; do
    refused "--spacing $v" compress "--spacing" "$W/o.dcv" \
        "$P-compress" "$W/h/sp.raw" "$W/o.dcv" --dims 8x8x8 --type u8 --spacing $v
done
nrrd "8 8 8" raw "spacings: 1 1 1.0001e4" "data file: sp.raw" >"$W/h/spr.nhdr"
refused "NRRD spacings 1 1 1.0001e4: more than 1e4 apart" compress "more than 10000 apart" "$W/o.dcv" \
    "$P-compress" "$W/h/spr.nhdr" "$W/o.dcv"
# the edges are taken, and what compress takes render takes, from every side
for v in "1e-12 1e-12 1e-12" "1e12 1e12 1e12" "1 1 1e4" "1e-4 1 1" "3e-9 3e-5 3e-5"; do
    nrrd "8 8 8" raw "spacings: $v" "data file: sp.raw" >"$W/h/spe.nhdr"
    r=ok
    "$P-compress" "$W/h/spe.nhdr" "$W/spe.dcv" --quiet 2>"$W/err" || r="compress failed"
    for view in 0,0 30,20 90,0 0,90 45,45 45,-45 135,30; do
        [ "$r" = ok ] || break
        timeout 20 "$P-render" "$W/spe.dcv" "$W/spe.png" --size 32x32 --view $view >/dev/null 2>>"$W/err" ||
            r="render --view $view failed"
    done
    if [ "$r" = ok ]; then ok "spacings $v: compressed and rendered at 7 views"; else bad "spacings $v: $r"; fi
done

# ---- size caps: a header's claims cost nothing until the data is there ------------------------------
# (issue 13: a 4 MB gzip NRRD claiming 8192x8192x64 took 4.2 GB and 7 minutes.)
head -c 4000000 /dev/zero | gzip -c >"$W/h/claim.gz"
nrrd "8192 8192 64" gzip "data file: claim.gz" | sed 's/type: uint8/type: uint16/' >"$W/h/claim.nhdr"
refused "a claim of 8192x8192x64 u16 over 4 MB of data" compress "ends before the volume does" "$W/o.dcv" \
    "$P-compress" "$W/h/claim.nhdr" "$W/o.dcv" --threads 1
if command -v /usr/bin/time >/dev/null 2>&1; then
    /usr/bin/time -f '%M' -o "$W/rss" "$P-compress" "$W/h/claim.nhdr" "$W/o.dcv" --threads 1 2>/dev/null || true
    if [ "$(tail -n 1 "$W/rss")" -lt 100000 ]; then ok "... in $(tail -n 1 "$W/rss") KiB peak"; else bad "claim: peak $(tail -n 1 "$W/rss") KiB"; fi
fi
refused "--max-memory 1G: refused before reading" compress "needs [0-9]+ MiB of workspace .* more than --max-memory 1024 MiB" \
    "$W/o.dcv" "$P-compress" "$W/h/claim.nhdr" "$W/o.dcv" --threads 1 --max-memory 1G
refused "--max-voxels 1M" compress "4294967296 voxels, more than --max-voxels 1048576" \
    "$W/o.dcv" "$P-compress" "$W/h/claim.nhdr" "$W/o.dcv" --max-voxels 1M
if "$P-compress" "$W/h/in.nhdr" "$W/mv.dcv" --max-voxels 512 --max-memory 64M --quiet 2>"$W/err"; then
    ok "--max-voxels 512 --max-memory 64M: an 8x8x8 volume fits"
else
    bad "caps refuse a volume within them"
fi

# every tool that opens a .dcv takes the same --max-voxels (default 2^36)
"$P-phantom-raw" "$W/mvx.raw" --dims 16x16x16
"$P-compress" "$W/mvx.raw" "$W/mvx.dcv" --dims 16x16x16 --type u16 --bits 12 --quiet
refused "info --max-voxels 4095" info "more voxels than --max-voxels 4095" "$W/o.txt" "$P-info" "$W/mvx.dcv" --max-voxels 4095
refused "slice --max-voxels 4095" slice "more voxels than --max-voxels 4095" "$W/o.png" \
    "$P-slice" "$W/mvx.dcv" "$W/o.png" --axis z --index 1 --max-voxels 4095
refused "render --max-voxels 4095" render "more voxels than --max-voxels 4095" "$W/o.png" \
    "$P-render" "$W/mvx.dcv" "$W/o.png" --size 16x16 --max-voxels 4095
refused "decompress --max-voxels 4095" decompress "more voxels than --max-voxels 4095" "$W/o.raw" \
    "$P-decompress" "$W/mvx.dcv" "$W/o.raw" --max-voxels 4095
if "$P-info" "$W/mvx.dcv" --max-voxels 4096 --summary >/dev/null 2>"$W/err" &&
    "$P-decompress" "$W/mvx.dcv" "$W/mvx.out" --max-voxels 4096 2>>"$W/err"; then
    ok "--max-voxels 4096: a 16^3 file opens"
else
    bad "--max-voxels 4096"
fi

test_end
