#!/usr/bin/env bash
# tests/test_dicom.sh - a DICOM series end to end: DICOM -> dcm2niix -> NIfTI -> dctvol.
#
# Run from the repository root after `make tools`:   bash tests/test_dicom.sh
# BIN=dir selects another directory of tool binaries (default build).
#
# Writes a real CT series itself with dcmtk's dump2dcm (one file per slice: CT Image
# Storage, 12 bits stored in 16, rescale intercept -1024, anisotropic pixels, slices
# written head to foot and in a shuffled file order), converts it with Debian's dcm2niix
# as a user would, compresses the .nii.gz, and checks what the user sees against the same
# voxels compressed straight from raw with the geometry the DICOM headers state (worked out
# here from the headers, not from dcm2niix's output):
#   - dctvol-info: space, spacing, HU rescale;
#   - renders at anterior, left, superior and 30,20 and the axial, coronal and sagittal
#     slices agree with the raw path (PSNR floors; the two storages differ in axis order and
#     blocking, so not bit for bit), and a wrongly declared frame does not (a control, so
#     that the comparison can fail);
#   - the CT presets take their Hounsfield-unit versions on the result.
# Needs dcm2niix and dump2dcm (Debian: dcm2niix, dcmtk); without them it says SKIP and
# exits 0, unless DCTVOL_REQUIRE_DICOM=1 (as .ci/run sets), when it fails.
set -eu

BIN=${BIN:-build}
P="$BIN/dctvol"
for t in phantom-raw compress decompress info slice render compare compare-raw; do
    if [ ! -x "$P-$t" ]; then
        echo "test_dicom.sh: $P-$t missing (run make tools first)" >&2
        exit 2
    fi
done
for t in dcm2niix dump2dcm; do
    if ! command -v "$t" >/dev/null 2>&1; then
        if [ "${DCTVOL_REQUIRE_DICOM:-0}" = 1 ]; then
            echo "test_dicom.sh: $t not found (apt-get install dcm2niix dcmtk)" >&2
            exit 1
        fi
        echo "SKIP test_dicom.sh: $t not found (apt-get install dcm2niix dcmtk)"
        exit 0
    fi
done
# shellcheck source=tests/common.sh
. "$(dirname "$0")/common.sh"
test_begin dicom
psnr() { "$P-compare" "$1" "$2" 2>"$W/err" | awk '/^psnr_db:/ { print $2 }'; }

# ---- the series --------------------------------------------------------------------------
# 48 columns x 40 rows x 24 slices; PixelSpacing 0.8 (rows) \ 0.9 (columns); slices 2.5 apart,
# the first at z = -100 and each next one 2.5 lower (towards the feet). A bright bar at low
# x, low y, first slices makes every mirror and axis exchange visible.
X=48 Y=40 Z=24
run "phantom-raw" "$P-phantom-raw" "$W/ph0.raw" --dims ${X}x${Y}x${Z} --kind ct
perl -e '
    my ($X, $Y, $Z, $in, $out, $dir) = @ARGV;
    open(my $f, "<:raw", $in) or die; local $/; my $d = <$f>; close $f;
    for my $z (0 .. 7) { for my $y (4 .. 9) { for my $x (3 .. 14) {
        substr($d, 2 * (($z * $Y + $y) * $X + $x), 2) = pack("v", 3000); } } }
    open(my $g, ">:raw", $out) or die; print $g $d; close $g;
    for my $z (0 .. $Z - 1) {
        open(my $s, ">:raw", "$dir/s$z.raw") or die;
        print $s substr($d, 2 * $z * $X * $Y, 2 * $X * $Y); close $s;
    }' $X $Y $Z "$W/ph0.raw" "$W/ph.raw" "$W"
mkdir "$W/series" "$W/nii"
uid=1.2.826.0.1.3680043.9.7781
dumps_ok=1
for k in $(seq 0 $((Z - 1))); do
    z=$(awk -v k="$k" 'BEGIN { print -100 - 2.5 * k }')
    # file names shuffled against the slice order (dcm2niix sorts by position)
    name=$(printf 'IM%04d' $(((k * 7) % Z)))
    cat >"$W/s$k.txt" <<EOF
(0002,0010) UI =LittleEndianExplicit
(0008,0016) UI =CTImageStorage
(0008,0018) UI [$uid.1.$k]
(0008,0060) CS [CT]
(0010,0010) PN [Phantom^Dctvol]
(0010,0020) LO [dctvol-test]
(0020,000d) UI [$uid.2]
(0020,000e) UI [$uid.3]
(0020,0011) IS [1]
(0020,0013) IS [$((k + 1))]
(0020,0032) DS [-20\\-16\\$z]
(0020,0037) DS [1\\0\\0\\0\\1\\0]
(0018,0050) DS [2.5]
(0028,0002) US 1
(0028,0004) CS [MONOCHROME2]
(0028,0010) US $Y
(0028,0011) US $X
(0028,0030) DS [0.8\\0.9]
(0028,0100) US 16
(0028,0101) US 12
(0028,0102) US 11
(0028,0103) US 0
(0028,1052) DS [-1024]
(0028,1053) DS [1]
(7fe0,0010) OW =$W/s$k.raw
EOF
    dump2dcm -q "$W/s$k.txt" "$W/series/$name" 2>"$W/err" || dumps_ok=0
done
if [ $dumps_ok = 1 ]; then ok "dump2dcm: $Z slices"; else bad "dump2dcm"; fi
run "dcm2niix" dcm2niix -z y -f ct -o "$W/nii" "$W/series"
if [ -s "$W/nii/ct.nii.gz" ]; then ok "dcm2niix wrote ct.nii.gz"; else bad "dcm2niix: no ct.nii.gz"; fi

# ---- compress: from the NIfTI, and from raw with the headers' geometry -------------------
# dcm2niix stores 12 unsigned bits as int16, so as signed values they need 13 bits (the raw
# path takes the same type and steps). DICOM's patient frame is LPS: voxel (i, j, k) lies at (-20, -16, -100) + 0.9 i (1,0,0)
# + 0.8 j (0,1,0) + 2.5 k (0,0,-1).
run "compress the NIfTI" "$P-compress" "$W/nii/ct.nii.gz" "$W/d.dcv" --bits 13 --unit HU --scale 0.1
run "compress the raw with the DICOM frame" "$P-compress" "$W/ph.raw" "$W/r.dcv" --dims ${X}x${Y}x${Z} \
    --type i16 --bits 13 --scale 0.1 --spacing 0.9,0.8,2.5 --space LPS --origin -20,-16,-100 \
    --direction 1,0,0,0,1,0,0,0,-1 --rescale 1,-1024 --unit HU
# the control: the same voxels declared with the frame turned 180 degrees about z (x and y
# mirrored: every one of the views below sees one of the two)
run "compress the raw, frame turned" "$P-compress" "$W/ph.raw" "$W/m.dcv" --dims ${X}x${Y}x${Z} \
    --type i16 --bits 13 --scale 0.1 --spacing 0.9,0.8,2.5 --space LPS --origin -20,-16,-100 \
    --direction -1,0,0,0,-1,0,0,0,-1 --rescale 1,-1024 --unit HU
"$P-info" "$W/d.dcv" >"$W/info" 2>"$W/err" || true
if grep -Eq '^volume +48 x 40 x 24 voxels, i16, 13 bits' "$W/info" &&
    grep -Eq '^spacing +0\.9(0*[0-9]*)?, 0\.8(0*[0-9]*)?, 2\.5' "$W/info" &&
    grep -Eq '^values +stored v means 1 v \+ -1024 HU' "$W/info" &&
    grep -Eq '^geometry +space (LPS|RAS)' "$W/info"; then
    ok "info: dims, spacing 0.9/0.8/2.5, rescale to HU, a patient space"
else
    cp "$W/info" "$W/err"
    bad "info of the DICOM-derived file"
fi

# ---- what the user sees --------------------------------------------------------------------
for v in anterior left superior 30,20; do
    "$P-render" "$W/d.dcv" "$W/d.png" --view $v --size 96x96 --preset ct-bone >/dev/null 2>"$W/err" || true
    "$P-render" "$W/r.dcv" "$W/r.png" --view $v --size 96x96 --preset ct-bone >/dev/null 2>"$W/err" || true
    "$P-render" "$W/m.dcv" "$W/m.png" --view $v --size 96x96 --preset ct-bone >/dev/null 2>"$W/err" || true
    a=$(psnr "$W/d.png" "$W/r.png")
    b=$(psnr "$W/m.png" "$W/r.png")
    if [ -n "$a" ] && [ -n "$b" ] && ge "$a" 40 && ! ge "$b" 30; then
        ok "render --view $v: DICOM path = raw path ($a dB; frame turned $b dB)"
    else
        bad "render --view $v: DICOM path $a dB, frame turned $b dB"
    fi
done
# slices: --index counts along the storage axis across the plane, and dcm2niix may store an axis
# in either direction, so both candidate indices of the DICOM path are tried: the one at the raw
# slice's position must agree and the other (across the bright bar from it) must not.
for spec in axial:5 coronal:6 sagittal:10; do
    ax=${spec%:*} k=${spec#*:}
    case $ax in
    axial) n=$Z ;; coronal) n=$Y ;; sagittal) n=$X ;;
    esac
    "$P-slice" "$W/r.dcv" "$W/r-$ax.png" --axis $ax --index $k >/dev/null 2>"$W/err" || true
    "$P-slice" "$W/d.dcv" "$W/d1-$ax.png" --axis $ax --index $k >/dev/null 2>"$W/err" || true
    "$P-slice" "$W/d.dcv" "$W/d2-$ax.png" --axis $ax --index $((n - 1 - k)) >/dev/null 2>"$W/err" || true
    a=$(psnr "$W/d1-$ax.png" "$W/r-$ax.png")
    b=$(psnr "$W/d2-$ax.png" "$W/r-$ax.png")
    if [ -n "$a" ] && [ -n "$b" ] && { { ge "$a" 40 && ! ge "$b" 30; } || { ge "$b" 40 && ! ge "$a" 30; }; }; then
        ok "slice --axis $ax: DICOM path = raw path (index $k: $a dB, index $((n - 1 - k)): $b dB)"
    else
        bad "slice --axis $ax: index $k $a dB, index $((n - 1 - k)) $b dB"
    fi
done
# the CT presets in HU: on an HU file ct-bone is ct-bone-hu
"$P-render" "$W/d.dcv" "$W/p1.png" --view anterior --size 64x64 --preset ct-bone >/dev/null 2>"$W/err" || true
"$P-render" "$W/d.dcv" "$W/p2.png" --view anterior --size 64x64 --tf <("$P-render" --print-preset ct-bone-hu) \
    >/dev/null 2>"$W/err" || true
if [ "$(psnr "$W/p1.png" "$W/p2.png")" = inf ]; then ok "preset ct-bone on the DICOM CT = ct-bone-hu"; else bad "ct-bone on HU"; fi

# ---- README's lines for a DICOM series (the block after <!-- readme-sh: dicom -->), as printed,
# with the series folder and the build directory put in; their picture is the one above
README=${README:-README.md}
awk '/^<!-- readme-sh: dicom -->$/ { m = 1; next } m == 1 && /^```sh$/ { m = 2; next }
     m == 2 && /^```$/ { exit } m == 2 { print }' "$README" >"$W/readme.sh"
binabs=$(cd "$BIN" && pwd)
if [ "$(grep -c . "$W/readme.sh")" -ge 3 ] && grep -q '^dcm2niix ' "$W/readme.sh"; then
    mkdir "$W/readme"
    sed -e "s#path/to/series/#$W/series/#g" -e "s#^build/#$binabs/#" "$W/readme.sh" >"$W/readme/run.sh"
    (cd "$W/readme" && bash -e run.sh) >"$W/out" 2>"$W/err" || true
    "$P-compress" "$W/nii/ct.nii.gz" "$W/rd.dcv" --unit HU --bits 13 --quiet 2>"$W/err" || true
    "$P-render" "$W/rd.dcv" "$W/rd.png" --view anterior --preset ct-bone >/dev/null 2>"$W/err" || true
    if [ -s "$W/readme/ct.png" ] && [ -s "$W/readme/ct-axial.png" ] &&
        [ "$(psnr "$W/readme/ct.png" "$W/rd.png")" = inf ]; then
        ok "README's DICOM lines run and render the series"
    else
        bad "README's DICOM lines"
    fi
else
    bad "README.md: no dicom block after <!-- readme-sh: dicom -->"
fi

test_end
