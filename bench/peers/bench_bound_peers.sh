#!/usr/bin/env bash
# bench_bound_peers.sh - `make bench-bound-peers` (mk/peers.mk): dctvol's
# residual layer (format 1.2, issue 15) against the lossless and error-bounded
# peers, on the volumes of ../shared/data.
#
# 1. Lossless: dctvol-compress --lossless (the default: the mse profile's lossy
#    layer at s = 1024; and the paper's at s = 1, 4, 1024), JPEG-LS slice by slice (CharLS,
#    bench/peers/jpegls_peer.c, NEAR = 0), zstd -19, xz -9: bytes and bits per
#    voxel; every dctvol file is decompressed and compared (cmp) with the input.
# 2. Error-bounded at SZ3's points of ../shared/REFERENCE-NUMBERS.md ("Peers":
#    absolute error bound eb, its bpv, SNR and max error; SZ3 ran elsewhere,
#    so its figures are copied, not measured here): dctvol-compress
#    --max-error E with E = floor(eb) (the same guarantee as SZ3's) over
#    s = 2, 4, 8, ..., 256, 1024; the smallest file, and the SNR interpolated at
#    SZ3's bpv (log bpv, linear dB, between the two sweep points around it);
#    and JPEG-LS near-lossless with NEAR = E. SNR and max error from
#    dctvol-compare-raw on the decompressed volume (eq. 19).
# Output: stdout and BOUND_DIR/results.md. Environment: BIN, PB, DATA, REFNUM,
# BOUND_DIR, BOUND_QUICK=1 (the CT head only, two s).
set -u

BIN=${BIN:-build}
PB=${PB:-$BIN/peers-bin}
DATA=${DATA:-../shared/data}
REFNUM=${REFNUM:-$DATA/../REFERENCE-NUMBERS.md}
W=${BOUND_DIR:-$BIN/bound-peers}
QUICK=${BOUND_QUICK:-0}
mkdir -p "$W"
out=$W/results.md
: >"$out"
say() { echo "$*" | tee -a "$out"; }

have_jls=1
[ -x "$PB/jpegls_peer" ] || have_jls=0

# volume rows: file dims type bits
vols="cthead8_256x256x99_u8.raw 256x256x99 u8 8
mri_ch2_181x217x181_u8.raw 181x217x181 u8 8
pelvis_512x512x150_u16.raw 512x512x150 u16 12"
[ "$QUICK" = 1 ] && vols="cthead8_256x256x99_u8.raw 256x256x99 u8 8"
scales="2 4 8 16 32 64 128 256 1024"
[ "$QUICK" = 1 ] && scales="4 16"

# SZ3's points (REFERENCE-NUMBERS.md, "Peers"): file eb bpv snr maxerr
sz3=$(bash "$(dirname "$0")/sz3_points.sh" "$REFNUM") || exit 1

bpv_of() { awk -v b="$1" -v n="$2" 'BEGIN { printf "%.4f", 8 * b / n }'; }
nvox() { echo "$1" | awk -Fx '{ print $1 * $2 * $3 }'; }

say "# dctvol's residual layer against lossless and error-bounded peers ($(date -u +%Y-%m-%d))"
say ""
say "## Lossless: bytes (bits per voxel)"
say ""
say "| volume | dctvol --lossless --scale 1 | --scale 4 | --scale 1024 | --lossless (the default: mse at 1024) | JPEG-LS (CharLS, per slice) | zstd -19 | xz -9 |"
say "|---|---|---|---|---|---|---|---|"
echo "$vols" | while read -r f dims ty bits; do
    [ -f "$DATA/$f" ] || { echo "bench-bound-peers: $DATA/$f missing: skipped"; continue; }
    n=$(nvox "$dims")
    row="| $f |"
    for s in 1 4 1024 default; do
        sopt="--scale $s"
        [ "$s" = default ] && sopt=""
        "$BIN/dctvol-compress" "$DATA/$f" "$W/l.dcv" --dims "$dims" --type "$ty" --bits "$bits" --lossless \
            $sopt --quiet || exit 1
        "$BIN/dctvol-decompress" "$W/l.dcv" "$W/l.raw" || exit 1
        cmp -s "$W/l.raw" "$DATA/$f" || { echo "bench-bound-peers: $f s=$s: not lossless"; exit 1; }
        b=$(stat -c %s "$W/l.dcv")
        row="$row $b ($(bpv_of "$b" "$n")) |"
    done
    if [ $have_jls = 1 ]; then
        b=$("$PB/jpegls_peer" "$DATA/$f" $(echo "$dims" | tr x ' ') "$ty" "$bits" 0 | awk '{ print $2 }')
        row="$row $b ($(bpv_of "$b" "$n")) |"
    else
        row="$row (libcharls-dev missing) |"
    fi
    b=$(zstd -19 -q -c "$DATA/$f" | wc -c)
    row="$row $b ($(bpv_of "$b" "$n")) |"
    b=$(xz -9 -c "$DATA/$f" | wc -c)
    say "$row $b ($(bpv_of "$b" "$n")) |"
done

say ""
say "## Error-bounded, at SZ3's points: every voxel within E"
say ""
say "| volume | E | SZ3: bpv, SNR | dctvol smallest: s, bpv, SNR, max error | dctvol SNR at SZ3's bpv | dctvol default (no --scale): lossy layer, bpv, SNR | JPEG-LS NEAR = E: bpv, SNR, max error |"
say "|---|---|---|---|---|---|---|"
echo "$sz3" | while read -r f eb sbpv ssnr smax; do
    dims=$(echo "$vols" | awk -v f="$f" '$1 == f { print $2 }')
    [ -n "$dims" ] && [ -f "$DATA/$f" ] || continue
    ty=$(echo "$vols" | awk -v f="$f" '$1 == f { print $3 }')
    bits=$(echo "$vols" | awk -v f="$f" '$1 == f { print $4 }')
    n=$(nvox "$dims")
    E=${eb%.*}
    : >"$W/sweep"
    for s in $scales; do
        "$BIN/dctvol-compress" "$DATA/$f" "$W/e.dcv" --dims "$dims" --type "$ty" --bits "$bits" --max-error "$E" \
            --scale "$s" --quiet || exit 1
        "$BIN/dctvol-decompress" "$W/e.dcv" "$W/e.raw" || exit 1
        st=$("$BIN/dctvol-compare-raw" "$DATA/$f" "$W/e.raw" --dims "$dims" --type "$ty" --bits "$bits" --max-err "$E") ||
            { echo "bench-bound-peers: $f E=$E s=$s: a voxel past E"; exit 1; }
        echo "$s $(bpv_of "$(stat -c %s "$W/e.dcv")" "$n") $(echo "$st" | awk '{ for (i = 1; i < NF; i++) { if ($i == "snr_db") s = $(i + 1); if ($i == "max_abs_diff") m = $(i + 1) } print s, m }')" >>"$W/sweep"
    done
    best=$(sort -k2,2g "$W/sweep" | head -n 1)
    at=$(awk -v t="$sbpv" '
        { b[NR] = $2; d[NR] = $3 }
        END {
            best = "none"
            for (i = 1; i <= NR; i++) for (j = 1; j <= NR; j++)
                if (b[i] <= t && b[j] >= t && b[j] > b[i]) {
                    v = d[i] + (d[j] - d[i]) * (log(t) - log(b[i])) / (log(b[j]) - log(b[i]))
                    if (best == "none" || v > best) best = v
                }
            if (best == "none") print "no sweep point at or below that size"; else printf "%.2f dB\n", best
        }' "$W/sweep")
    # the default: two candidate lossy layers, the smaller file kept
    "$BIN/dctvol-compress" "$DATA/$f" "$W/d.dcv" --dims "$dims" --type "$ty" --bits "$bits" --max-error "$E" \
        >"$W/d.log" || exit 1
    "$BIN/dctvol-decompress" "$W/d.dcv" "$W/e.raw" || exit 1
    st=$("$BIN/dctvol-compare-raw" "$DATA/$f" "$W/e.raw" --dims "$dims" --type "$ty" --bits "$bits" --max-err "$E") ||
        { echo "bench-bound-peers: $f E=$E default: a voxel past E"; exit 1; }
    if grep -q "quantization: flat" "$W/d.log"; then dl="flat steps 4E"; else dl="paper s = 1024"; fi
    dflt="$dl, $(bpv_of "$(stat -c %s "$W/d.dcv")" "$n"), $(echo "$st" | awk '{ for (i = 1; i < NF; i++) if ($i == "snr_db") printf "%.2f dB", $(i + 1) }')"
    jl="(libcharls-dev missing)"
    if [ $have_jls = 1 ]; then
        jl=$("$PB/jpegls_peer" "$DATA/$f" $(echo "$dims" | tr x ' ') "$ty" "$bits" "$E" |
            awk '{ printf "%s, %.2f dB, %s", $4, $6, $8 }')
    fi
    set -- $best
    say "| $f | $E | $sbpv, $ssnr dB | s = $1: $2, $3 dB, $4 | $at | $dflt | $jl |"
done
echo "bench-bound-peers: results in $out"
