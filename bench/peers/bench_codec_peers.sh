#!/usr/bin/env bash
# bench_codec_peers.sh - `make bench-codec-peers` (mk/peers.mk): runs
# bench/peers/codec_peers (dctvol's codec vs ZFP, SZ3 points beside) on the
# three shared volumes of DATA, or with PEERS_QUICK=1 on a small CT-like phantom
# made by dctvol-phantom-raw. Results: stdout and PEERS_DIR/codec-results.md.
# Environment (from mk/peers.mk): BIN, PB, DATA, PEERS_DIR, PEERS_QUICK,
# PEERS_REPS (default 5, quick 1), REFNUM (../shared/REFERENCE-NUMBERS.md).
set -u

BIN=${BIN:-build}
PB=${PB:-$BIN/peers-bin}
DATA=${DATA:-../shared/data}
W=${PEERS_DIR:-$BIN/peers}
QUICK=${PEERS_QUICK:-0}
REFNUM=${REFNUM:-$DATA/../REFERENCE-NUMBERS.md}
mkdir -p "$W/vol"
T0=$(date +%s)
if [ "$QUICK" = 1 ]; then
    REPS=${PEERS_REPS:-1}
    "$BIN/dctvol-phantom-raw" "$W/vol/codec-phantom.raw" --dims 64x64x48 --kind ct >/dev/null || exit 1
    VOLS="$W/vol/codec-phantom.raw:64x64x48:u16:12"
else
    REPS=${PEERS_REPS:-5}
    for f in cthead8_256x256x99_u8.raw pelvis_512x512x150_u16.raw mri_ch2_181x217x181_u8.raw; do
        if [ ! -f "$DATA/$f" ]; then
            echo "bench-codec-peers: no $f in $DATA (make bench-codec-peers DATA=dir, or PEERS_QUICK=1 for a phantom): skipped"
            exit 0
        fi
    done
    VOLS="$DATA/cthead8_256x256x99_u8.raw:256x256x99:u8:8 $DATA/pelvis_512x512x150_u16.raw:512x512x150:u16:12
          $DATA/mri_ch2_181x217x181_u8.raw:181x217x181:u8:8"
fi
{
    echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')), load $(cut -d' ' -f1-3 /proc/loadavg), dctvol $(git rev-parse --short HEAD 2>/dev/null)"
    # shellcheck disable=SC2086
    "$PB/codec_peers" --reps "$REPS" --ref "$REFNUM" $VOLS || exit 1
    echo ""
    echo "bench-codec-peers: $(( $(date +%s) - T0 )) s"
} | tee "$W/codec-results.md"
exit "${PIPESTATUS[0]}"
