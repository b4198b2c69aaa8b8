#!/usr/bin/env bash
# bench_profiles.sh - `make bench-profiles` (mk/peers.mk): the quantization
# profiles of dctvol-compress (--profile paper: Table I's steps, rounded, the
# paper's coder; --profile mse: flat steps and a dead zone of 0.2 step) against
# SZ3's points of ../shared/REFERENCE-NUMBERS.md ("Peers"), on the volumes of
# ../shared/data, and the decoder's speed on files of both profiles.
#
# 1. Rate-distortion: each profile over s = 1/8 .. 256 (powers of two), and
#    each of its two changes alone (flat steps with rounding; Table I's steps
#    with the dead zone), and both profiles in format 2 (--format 2: every
#    voxel coded once); bits
#    per voxel over every byte of the file and SNR (eq. 19) as dctvol-compress
#    measures them over every voxel; the SNR at SZ3's bpv interpolated between
#    the two sweep points around it (log bpv, linear dB), beside SZ3's. The
#    8-bit volumes use Table I's absolute steps (--qbits 12), as the reference
#    numbers do. SZ3 ran elsewhere: its figures are copied, not measured.
# 2. Decoding speed: the pelvis with the paper's steps at s = 1 and an mse
#    file of about the same size in format 1 and in format 2,
#    dctvol-decompress --threads 1 (accurate IDCT) in turns, PROF_REPS times
#    each; min and median wall seconds and Mvoxels/s, and the ratios of the
#    medians.
# Output: stdout and PROF_DIR/results.md. Environment: BIN, DATA, REFNUM, PROF_DIR,
# PROF_REPS (default 5), PROF_QUICK=1 (the CT head only, fewer s, no timing).
set -u

BIN=${BIN:-build}
DATA=${DATA:-../shared/data}
REFNUM=${REFNUM:-$DATA/../REFERENCE-NUMBERS.md}
W=${PROF_DIR:-$BIN/profiles}
REPS=${PROF_REPS:-5}
QUICK=${PROF_QUICK:-0}
mkdir -p "$W"
out=$W/results.md
: >"$out"
say() { echo "$*" | tee -a "$out"; }

# volume rows: key file dims type options
vols="ct cthead8_256x256x99_u8.raw 256x256x99 u8 --qbits=12
mri mri_ch2_181x217x181_u8.raw 181x217x181 u8 --qbits=12
pel pelvis_512x512x150_u16.raw 512x512x150 u16 --bits=12"
# SZ3 (REFERENCE-NUMBERS.md "Peers"): file eb bpv snr maxerr
sz3=$(bash "$(dirname "$0")/sz3_points.sh" "$REFNUM") || exit 1
scales="0.125 0.25 0.5 1 2 4 8 16 32 64 128 256"
if [ "$QUICK" = 1 ]; then
    vols=$(echo "$vols" | head -1)
    scales="1 4 16"
fi

for f in $(echo "$vols" | awk '{ print $2 }'); do
    if [ ! -r "$DATA/$f" ]; then
        echo "bench-profiles: cannot read $DATA/$f: point DATA= at the shared volumes" >&2
        exit 1
    fi
done

say "# Quantization profiles against SZ3 ($(date -u +%Y-%m-%d), $(uname -m))"
say ""
say "| volume | SZ3 bpv | SZ3 SNR | paper | flat steps only | dead zone only | mse | mse - SZ3 | format 2 paper | format 2 mse | format 2 mse - SZ3 |"
say "|---|---|---|---|---|---|---|---|---|---|---|"
echo "$vols" | while read -r key f dims ty opt; do
    for prof in paper flat dz mse f2paper f2mse; do
        case $prof in
        flat) popt="--steps flat" ;;
        dz) popt="--dead-zone 0.2" ;;
        f2paper) popt="--profile paper --format 2" ;;
        f2mse) popt="--profile mse --format 2" ;;
        *) popt="--profile $prof" ;;
        esac
        : >"$W/$key.$prof"
        for s in $scales; do
            "$BIN/dctvol-compress" "$DATA/$f" "$W/t.dcv" --dims "$dims" --type "$ty" ${opt/=/ } --scale "$s" \
                $popt --threads 2 >"$W/log" || exit 1
            awk -v s="$s" '/bits\/voxel/ { b = $(NF - 1) } /^  SNR/ { print s, b, $2 }' "$W/log" >>"$W/$key.$prof"
        done
    done
    echo "$sz3" | awk -v f="$f" '$1 == f { print $3, $4 }' | while read -r sb ss; do
        at() {
            sort -n -k2 "$1" | awk -v t="$sb" '
                { b[NR] = $2; d[NR] = $3 }
                END {
                    for (i = 1; i < NR; i++)
                        if (b[i] <= t && t <= b[i + 1]) {
                            u = (log(t) - log(b[i])) / (log(b[i + 1]) - log(b[i]))
                            printf "%.2f", d[i] + u * (d[i + 1] - d[i]); exit
                        }
                    printf "-"
                }'
        }
        p=$(at "$W/$key.paper")
        fl=$(at "$W/$key.flat")
        dz=$(at "$W/$key.dz")
        m=$(at "$W/$key.mse")
        g=$(awk -v m="$m" -v s="$ss" 'BEGIN { if (m == "-") print "-"; else printf "%+.2f", m - s }')
        p2=$(at "$W/$key.f2paper")
        m2=$(at "$W/$key.f2mse")
        g2=$(awk -v m="$m2" -v s="$ss" 'BEGIN { if (m == "-") print "-"; else printf "%+.2f", m - s }')
        say "| $key | $sb | $ss | $p | $fl | $dz | $m | $g | $p2 | $m2 | $g2 |"
    done
done
say ""
say "Sweeps (s, bpv, SNR dB): $W/<volume>.<profile>"

[ "$QUICK" = 1 ] && exit 0

# 2. decoding speed, pelvis: paper s = 1 against mse at about its size, in
# format 1 (pm) and format 2 (p2)
f=$DATA/pelvis_512x512x150_u16.raw
"$BIN/dctvol-compress" "$f" "$W/pp.dcv" --dims 512x512x150 --type u16 --bits 12 --scale 1 --quiet || exit 1
target=$(stat -c %s "$W/pp.dcv")
for k in pm p2; do
    best=""
    fmt=$([ "$k" = pm ] && echo 1 || echo 2)
    for s in 1.2 1.4 1.6 1.8 2 2.1 2.2 2.3 2.4 2.5 2.6 2.8 3; do
        "$BIN/dctvol-compress" "$f" "$W/t.dcv" --dims 512x512x150 --type u16 --bits 12 --scale "$s" --profile mse \
            --format "$fmt" --quiet
        sz=$(stat -c %s "$W/t.dcv")
        d=$(awk -v a="$sz" -v b="$target" 'BEGIN { x = a - b; print x < 0 ? -x : x }')
        if [ -z "$best" ] || [ "$d" -lt "$bestd" ]; then best=$s; bestd=$d; cp "$W/t.dcv" "$W/$k.dcv"; fi
    done
    eval "best_$k=$best"
done
say ""
say "Decoding the pelvis, one thread, accurate IDCT ($REPS turns each, interleaved):"
: >"$W/times"
for r in $(seq "$REPS"); do
    for k in pp pm p2; do
        t0=$(date +%s.%N)
        "$BIN/dctvol-decompress" "$W/$k.dcv" "$W/o.raw" --threads 1 || exit 1
        t1=$(date +%s.%N)
        echo "$k $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f", b - a }')" >>"$W/times"
    done
done
for k in pp pm p2; do
    case $k in
    pp) name="paper s = 1" ;;
    pm) name="mse s = $best_pm" ;;
    *) name="format 2, mse s = $best_p2" ;;
    esac
    awk -v k="$k" '$1 == k { print $2 }' "$W/times" | sort -n | awk -v n="$name" -v sz="$(stat -c %s "$W/$k.dcv")" '
        { t[NR] = $1 }
        END { med = NR % 2 ? t[(NR + 1) / 2] : (t[NR / 2] + t[NR / 2 + 1]) / 2
              printf "- %s: %d bytes, min %.3f s, median %.3f s (%.0f Mvoxels/s at the median)\n", n, sz, t[1], med, 39321600 / med / 1e6 }' | tee -a "$out"
done
awk '{ v[$1] = v[$1] " " $2 } END { print v["pp"] "|" v["pm"] "|" v["p2"] }' "$W/times" | awk -F'|' '
    function med(s,  a, n, i, j, x) { n = split(s, a, " "); for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { x = a[i]; a[i] = a[j]; a[j] = x }
                                       return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
    { printf "- ratio of medians, mse / paper: %.3f; format 2 mse / paper: %.3f\n", med($2) / med($1), med($3) / med($1) }' | tee -a "$out"
