#!/bin/bash
# bench_lod.sh - the level-of-detail trade (issue 14 items 4 and 5;
# docs/ACCURACY.md "Level of detail", docs/SCALING.md "Level of detail"):
# for each volume and image size, dctvol-render at --lod 0 (the
# full-resolution picture), 1, 2, 3 and auto, runs interleaved (0 1 2 3 auto
# 0 1 2 3 auto ...), one thread; per level the min and median render time
# (--stats time_ms, PNG writing excluded), the bytes read, the samples, the
# level auto chose, and the PSNR of the picture against the level-0 one
# (dctvol-compare); with LOD_RSS=1 also the peak RSS of each level's first
# run (/usr/bin/time %M). With ImageMagick's convert on the PATH and sizes up
# to LOD_SS_MAX (512), a second reference: level 0 rendered at 4x the size
# and box-filtered down (-filter box -resize 25%), less aliased than the
# level-0 picture itself; psnr_ss is each level's PSNR against it ("-"
# without). One line per (volume, size, level) in $LOD_DIR/lod.txt:
#   volume size level lod_chosen min_ms median_ms bytes_read samples psnr_db peak_kb psnr_ss
#
# Volumes: the CT head (8 bits, spacing 1:1:2) and the pelvis (12 bits) of
# ../shared/data (LOD_DATA), compressed at s = 1 with their spacing, and the
# CT-like phantom at LOD_BIG^3 made by dctvol-phantom (--kind ct; 1024^3
# takes 100 MB and 20-40 s on two threads). Each is rendered with a bone
# preset at the views of the scaling runs (30,20).
#
#   tests/bench_lod.sh [BUILD]       (environment: LOD_DIR, LOD_DATA,
#                                     LOD_SIZES, LOD_RUNS, LOD_BIG, LOD_VOLS, LOD_RSS)
set -euo pipefail
B=${1:-build}
DIR=${LOD_DIR:-/tmp/dctvol-lod}
DATA=${LOD_DATA:-../shared/data}
SIZES=${LOD_SIZES:-256 512 1024 2048}
RUNS=${LOD_RUNS:-3}
BIG=${LOD_BIG:-1024}
VOLS=${LOD_VOLS:-cthead pelvis phantom}
RSS=${LOD_RSS:-0}
SSMAX=${LOD_SS_MAX:-512}
LEVELS="0 1 2 3 auto"
mkdir -p "$DIR"
out=$DIR/lod.txt
: >"$out"

make_vol() {
    case $1 in
    cthead)
        [ -s "$DIR/cthead.dcv" ] || "$B/dctvol-compress" "$DATA/cthead8_256x256x99_u8.raw" "$DIR/cthead.dcv" \
            --dims 256x256x99 --type u8 --spacing 1,1,2 --quiet
        echo "--preset ct-bone --view 30,20" ;;
    pelvis)
        [ -s "$DIR/pelvis.dcv" ] || "$B/dctvol-compress" "$DATA/pelvis_512x512x150_u16.raw" "$DIR/pelvis.dcv" \
            --dims 512x512x150 --type u16 --bits 12 --quiet
        echo "--preset ct-bone --view 30,20" ;;
    phantom)
        [ -s "$DIR/phantom.dcv" ] || "$B/dctvol-phantom" "$DIR/phantom.dcv" --kind ct --dims "${BIG}x${BIG}x${BIG}" \
            --threads 2 --quiet
        echo "--preset ct-bone-skin --view 30,20" ;;
    esac
}

key() { sed -n "s/^$1: //p" "$2"; }

for v in $VOLS; do
    view=$(make_vol "$v")
    for s in $SIZES; do
        declare -A T=()
        for r in $(seq 1 "$RUNS"); do
            for l in $LEVELS; do
                png=$DIR/$v-$s-$l.png
                st=$DIR/$v-$s-$l.stats
                # shellcheck disable=SC2086
                if [ "$RSS" = 1 ] && [ "$r" = 1 ]; then
                    /usr/bin/time -f "%M" -o "$DIR/$v-$s-$l.rss" "$B/dctvol-render" "$DIR/$v.dcv" "$png" $view \
                        --size "${s}x$s" --lod "$l" --threads 1 --stats >"$st"
                else
                    "$B/dctvol-render" "$DIR/$v.dcv" "$png" $view --size "${s}x$s" --lod "$l" --threads 1 \
                        --stats >"$st"
                fi
                T[$l]="${T[$l]:-} $(key time_ms "$st")"
            done
        done
        ss=
        if command -v convert >/dev/null && [ "$s" -le "$SSMAX" ]; then
            # shellcheck disable=SC2086
            "$B/dctvol-render" "$DIR/$v.dcv" "$DIR/$v-$s-ss4.png" $view --size "$((4 * s))x$((4 * s))" --threads 2
            convert "$DIR/$v-$s-ss4.png" -filter box -resize 25% "$DIR/$v-$s-ss.png"
            ss=$DIR/$v-$s-ss.png
        fi
        for l in $LEVELS; do
            st=$DIR/$v-$s-$l.stats
            read -r tmin tmed <<<"$(printf '%s\n' ${T[$l]} | sort -g | awk '{ a[NR] = $1 } END { print a[1], a[int((NR + 1) / 2)] }')"
            if [ "$l" = 0 ]; then p=inf; else p=$("$B/dctvol-compare" "$DIR/$v-$s-0.png" "$DIR/$v-$s-$l.png" | key psnr_db /dev/stdin); fi
            rss=-
            [ -s "$DIR/$v-$s-$l.rss" ] && rss=$(tail -n 1 "$DIR/$v-$s-$l.rss")
            pss=-
            [ -n "$ss" ] && pss=$("$B/dctvol-compare" "$ss" "$DIR/$v-$s-$l.png" | key psnr_db /dev/stdin)
            echo "$v $s $l $(key lod "$st") $tmin $tmed $(key bytes_read "$st") $(key samples "$st") $p $rss $pss" | tee -a "$out"
        done
        unset T
    done
done
