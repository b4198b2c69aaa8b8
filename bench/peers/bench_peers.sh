#!/usr/bin/env bash
# bench_peers.sh - `make bench-peers` (mk/peers.mk): VTK's
# vtkFixedPointVolumeRayCastMapper (bench/peers/vtk_render.py), VolPack's
# shear-warp (vp_render) and dctvol-render (from a .dcv of dctvol-compress,
# s = 1) on the same volume, views and transfer functions. For each volume and
# transfer function (ct-bone, ct-skin):
#   - time to first image: one process that loads, preprocesses (VTK: gradients
#     and tables on the first Render; VolPack: normals and vpClassifyVolume;
#     dctvol: nothing, the .dcv is made once beforehand) and renders one frame,
#     wall time of the whole process (runstat);
#   - time per frame: a turntable of PEERS_FRAMES views (azimuth 360/N apart,
#     elevation 20) in one process, frames 1..N-1 (frame 0 includes set-up);
#     for dctvol one process per frame unless `dctvol-render --help` mentions
#     --frames, with the renderer's own time_ms (--stats);
#   - peak RSS of the first-image process and of the turntable (for dctvol without
#     --frames: the largest of its processes);
#   - PSNR of the first image against ref_render's double-precision pictures,
#     pre-classified and post-classified (step 1/8, no early termination).
# Runs are interleaved (VTK, VolPack, dctvol, VTK, ...) PEERS_REPS times; min and
# median. Then the alignment proof: an opaque white surface at the skin threshold,
# no shading (silhouettes), two views, each peer against both references
# (imgstat align). Results: stdout and PEERS_DIR/results.md.
# Environment (from mk/peers.mk): BIN, PB (bench binaries), DATA, PEERS_DIR,
# PEERS_QUICK, PEERS_REPS, PEERS_FRAMES, PEERS_REF_THREADS, PEERS_PYTHON.
set -u

BIN=${BIN:-build}
PB=${PB:-$BIN/peers-bin}
DATA=${DATA:-../shared/data}
W=${PEERS_DIR:-$BIN/peers}
QUICK=${PEERS_QUICK:-0}
PY=${PEERS_PYTHON:-/usr/bin/python3}
RT=${PEERS_REF_THREADS:-2}
HERE=$(cd "$(dirname "$0")" && pwd)

if ! command -v xvfb-run >/dev/null 2>&1 || ! "$PY" -c 'import vtkmodules.vtkRenderingVolume' 2>/dev/null; then
    echo "bench-peers: VTK not found (apt-get install python3-vtk9 xvfb): skipped"
    exit 0
fi
if [ "$QUICK" != 1 ] && { [ ! -f "$DATA/cthead8_256x256x99_u8.raw" ] || [ ! -f "$DATA/pelvis_512x512x150_u16.raw" ]; }; then
    echo "bench-peers: no cthead8_256x256x99_u8.raw and pelvis_512x512x150_u16.raw in $DATA" \
         "(make bench-peers DATA=dir, or PEERS_QUICK=1 for a phantom): skipped"
    exit 0
fi
# One X server for the whole run (VTK renders offscreen into its window).
if [ -z "${PEERS_IN_XVFB:-}" ]; then
    PEERS_IN_XVFB=1 exec xvfb-run -a -s "-screen 0 1280x1024x24" bash "$0" "$@"
fi

T_START=$(date +%s)
if [ "$QUICK" = 1 ]; then
    REPS=${PEERS_REPS:-1}
    NF=${PEERS_FRAMES:-3}
    SIZE=128x128
else
    REPS=${PEERS_REPS:-3}
    NF=${PEERS_FRAMES:-8}
    SIZE=512x512
fi
ORBIT=$(awk -v n="$NF" 'BEGIN { printf "%g", 360 / n }')
AZ0=30
EL=20
mkdir -p "$W/tf" "$W/vol" "$W/ref" "$W/out" "$W/log"
RES="$W/results.md"
: >"$RES"
say() { echo "$*" | tee -a "$RES"; }
kv() { awk -v k="$2:" '$1 == k { print $2; exit }' "$1"; }
# min and median of the numbers on stdin
minmed() { sort -g | awk '{ v[NR] = $1 } END { if (NR == 0) { print "- -"; exit }
    m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.3f %.3f\n", v[1], m }'; }
frame_times() { awk '/^frame:/ { f = $2 } /^time_ms:/ { if (f >= 1) print $2 }' "$@"; }

# One thread for dctvol too when dctvol-render has --threads (its default is every CPU);
# then also a row "dctvol-mt" with the default (every CPU), when there are several.
DT=""
MT=""
if "$BIN/dctvol-render" --help 2>&1 | grep -q -- '--threads'; then
    DT="--threads 1"
    [ "$(nproc)" -gt 1 ] && MT=dctvol-mt
fi
# The peers and the references frame the whole volume: so does dctvol (its default, --fit
# content, frames what the transfer function shows)
FIT=""
if "$BIN/dctvol-render" --help 2>&1 | grep -q -- '--fit volume'; then
    FIT="--fit volume"
    DT="${DT:+$DT }$FIT"
fi
if "$BIN/dctvol-render" --help 2>&1 | grep -q -- '--frames'; then
    DCTVOL_FRAMES=1
    say "dctvol: build/dctvol-render has --frames: the turntable is one process (its default --cache)${DT:+, $DT}"
else
    DCTVOL_FRAMES=0
    say "dctvol: build/dctvol-render --help does not mention --frames: one process per frame," \
        "time per frame = the renderer's time_ms (--stats) of each process"
fi
say "VTK $("$PY" -c 'from vtkmodules.vtkCommonCore import vtkVersion; print(vtkVersion.GetVTKVersion())')" \
    "(vtkFixedPointVolumeRayCastMapper; one thread: vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)," \
    "SetNumberOfThreads(1), vtkSMPTools.Initialize(1)), VolPack $(dpkg-query -W -f '${Version}' libvolpack1-dev 2>/dev/null)," \
    "harness at $(git -C "$HERE" rev-parse --short HEAD 2>/dev/null), dctvol tools from $BIN"
say "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')), load $(cut -d' ' -f1-3 /proc/loadavg)"
say "images $SIZE, turntable $NF frames from azimuth $AZ0 by $ORBIT degrees, elevation $EL; $REPS interleaved repetitions"

# volumes: name file dims type bits spacing
if [ "$QUICK" = 1 ]; then
    "$BIN/dctvol-phantom-raw" "$W/vol/phantom.raw" --dims 96x96x64 --kind ct >/dev/null || exit 1
    VOLS="phantom $W/vol/phantom.raw 96x96x64 u16 12 1,1,1.5"
else
    VOLS="cthead8 $DATA/cthead8_256x256x99_u8.raw 256x256x99 u8 8 1,1,2
pelvis $DATA/pelvis_512x512x150_u16.raw 512x512x150 u16 12 1,1,1"
fi
TFS="ct-bone ct-skin"
# (rewritten only when they change, so that cached references stay valid)
keep() { if cmp -s "$1.new" "$1"; then rm -f "$1.new"; else mv -f "$1.new" "$1"; fi; }
for t in $TFS; do "$BIN/dctvol-render" --print-preset "$t" >"$W/tf/$t.tf.new"; keep "$W/tf/$t.tf"; done
cat >"$W/tf/silhouette.tf.new" <<'EOF'
# opaque white surface at the air/skin threshold, no shading: silhouettes
units fraction
alpha 0.12 0
alpha 0.125 1
color 0 1 1 1
gradient off
shading off
EOF
keep "$W/tf/silhouette.tf"

# ref NAME FILE DIMS TYPE BITS SP TF AZ MODEL -> $W/ref/NAME-TF-AZ-MODEL-SIZE.png (kept while
# newer than ref_render and the transfer-function file)
ref() {
    local out="$W/ref/$1-$7-$8-$9-$SIZE.png"
    { [ "$out" -nt "$PB/ref_render" ] && [ "$out" -nt "$W/tf/$7.tf" ]; } || "$PB/ref_render" "$2" "$out" --dims "$3" --type "$4" --bits "$5" --spacing "$6" \
        --tf "$W/tf/$7.tf" --view "$8,$EL" --size "$SIZE" --model "$9" --threads "$RT" >>"$W/log/ref.log" ||
        rm -f "$out"
    echo "$out"
}
need() { [ -s "$1" ] || { echo "bench-peers: $1 missing (see $W/log)" >&2; exit 1; }; }

# run_peer PEER NAME FILE DIMS TYPE BITS SP TF FRAMES TAG: one process (several for
# dctvol without --frames); stats in $W/log/TAG.stat, output in $W/log/TAG.log,
# pictures $W/out/TAG-KKKK.png
run_peer() {
    local peer=$1 name=$2 file=$3 dims=$4 type=$5 bits=$6 sp=$7 tf=$8 nf=$9 tag=${10} k
    local log="$W/log/$tag.log" st="$W/log/$tag.stat"
    case $peer in
    vtk)
        LP_NUM_THREADS=1 "$PB/runstat" "$st" "$PY" "$HERE/vtk_render.py" "$file" "$W/out/$tag" --dims "$dims" \
            --type "$type" --bits "$bits" --spacing "$sp" --tf "$W/tf/$tf-$type$bits.tf" --view "$AZ0,$EL" \
            --frames "$nf" --orbit "$ORBIT" --size "$SIZE" ${VTK_STEP:+--step "$VTK_STEP"} >"$log" 2>"$log.err" ;;
    volpack)
        "$PB/runstat" "$st" "$PB/vp_render" "$file" "$W/out/$tag" --dims "$dims" --type "$type" --bits "$bits" \
            --spacing "$sp" --tf "$W/tf/$tf.tf" --view "$AZ0,$EL" --frames "$nf" --orbit "$ORBIT" \
            --size "$SIZE" >"$log" 2>"$log.err" ;;
    dctvol | dctvol-mt)
        local dt=$DT
        [ "$peer" = dctvol-mt ] && dt=$FIT
        if [ "$DCTVOL_FRAMES" = 1 ] && [ "$nf" -gt 1 ]; then # OUT.png -> OUT-0000.png, ...
            # shellcheck disable=SC2086
            "$PB/runstat" "$st" "$BIN/dctvol-render" "$W/vol/$name.dcv" "$W/out/$tag.png" $dt --tf "$W/tf/$tf.tf" \
                --view "$AZ0,$EL" --size "$SIZE" --frames "$nf" --orbit "$ORBIT" --stats >"$log" 2>"$log.err"
        else
            : >"$log"
            : >"$st"
            for k in $(seq 0 $((nf - 1))); do
                # shellcheck disable=SC2086
                "$PB/runstat" "$st.$k" "$BIN/dctvol-render" "$W/vol/$name.dcv" "$W/out/$tag-$(printf %04d "$k").png" $dt \
                    --tf "$W/tf/$tf.tf" --view "$(awk -v a="$AZ0" -v k="$k" -v o="$ORBIT" 'BEGIN { print a + k * o }'),$EL" \
                    --size "$SIZE" --stats >"$log.$k" 2>>"$log.err"
                { echo "frame: $k"; cat "$log.$k"; } >>"$log"
                cat "$st.$k" >>"$st"
            done
        fi ;;
    esac
    if [ -s "$log.err" ] || [ ! -s "$W/out/$tag-0000.png" ]; then
        echo "bench-peers: $peer on $name ($tf) failed:" >&2
        cat "$log.err" >&2
        exit 1
    fi
}

ALIGN=""
CHECKS=""
FAILED=0
# check WHAT VALUE OP LIMIT: a sanity check of the run (the smoke test's assertions)
check() {
    if awk -v v="$2" -v l="$4" -v op="$3" 'BEGIN { if (v == "inf") v = 1e9; exit !(op == ">=" ? v >= l : (v < 0 ? -v : v) <= l) }'; then
        CHECKS="$CHECKS
check: $1: $2 (${3} $4) ok"
    else
        CHECKS="$CHECKS
check: $1: $2 (${3} $4) FAILED"
        FAILED=1
    fi
}
for v in $(echo "$VOLS" | awk '{ print NR }'); do
    set -- $(echo "$VOLS" | sed -n "${v}p")
    name=$1 file=$2 dims=$3 type=$4 bits=$5 sp=$6
    say ""
    say "#### $name ($dims $type, $bits bits, spacing $sp)"
    "$PB/runstat" "$W/log/$name-compress.stat" "$BIN/dctvol-compress" "$file" "$W/vol/$name.dcv" --dims "$dims" \
        --type "$type" --bits "$bits" --spacing "$sp" >"$W/log/$name-compress.log" || exit 1
    say "dctvol-compress (s = 1, once; not in the times below): $(kv "$W/log/$name-compress.stat" wall_s) s," \
        "$(grep -o 'ratio [^,]*' "$W/log/$name-compress.log" | head -1), $(stat -c %s "$W/vol/$name.dcv") bytes," \
        "peak RSS $(kv "$W/log/$name-compress.stat" maxrss_kb) KB"
    for t in $TFS silhouette; do
        "$PB/ref_render" --resolve-tf "$W/tf/$t.tf" --type "$type" --bits "$bits" >"$W/tf/$t-$type$bits.tf" || exit 1
    done
    for t in $TFS; do
        rpre=$(ref "$name" "$file" "$dims" "$type" "$bits" "$sp" "$t" "$AZ0" pre)
        rpost=$(ref "$name" "$file" "$dims" "$type" "$bits" "$sp" "$t" "$AZ0" post)
        need "$rpre"
        need "$rpost"
        for rep in $(seq 1 "$REPS"); do
            for peer in vtk volpack dctvol $MT; do
                run_peer "$peer" "$name" "$file" "$dims" "$type" "$bits" "$sp" "$t" 1 "$name-$t-$peer-first-$rep"
                run_peer "$peer" "$name" "$file" "$dims" "$type" "$bits" "$sp" "$t" "$NF" "$name-$t-$peer-orbit-$rep"
            done
        done
        # not timed: dctvol's renderer on the uncompressed original (the share of the compression), the
        # same at the references' step and without early termination (dctvol's model: checks the
        # pre-classified reference), and VTK at the references' step
        # shellcheck disable=SC2086
        "$BIN/dctvol-render" "$file" "$W/out/$name-$t-dctvol-raw-0000.png" $DT --dims "$dims" --type "$type" \
            --bits "$bits" --spacing "$sp" --tf "$W/tf/$t.tf" --view "$AZ0,$EL" --size "$SIZE" >/dev/null || exit 1
        # shellcheck disable=SC2086
        "$BIN/dctvol-render" "$file" "$W/out/$name-$t-dctvol-fine-0000.png" $DT --dims "$dims" --type "$type" \
            --bits "$bits" --spacing "$sp" --tf "$W/tf/$t.tf" --view "$AZ0,$EL" --size "$SIZE" --step 0.125 \
            --termination 1 >/dev/null || exit 1
        VTK_STEP=0.125 run_peer vtk "$name" "$file" "$dims" "$type" "$bits" "$sp" "$t" 1 "$name-$t-vtk-fine"
        say ""
        say "##### $name, $t"
        say ""
        say "| renderer | first image s (min / median) | CPU s of it (median) | per frame ms (min / median) | peak RSS MB, first image / turntable | PSNR dB vs pre-classified ref | PSNR dB vs post-classified ref |"
        say "|---|---|---|---|---|---|---|"
        for peer in vtk volpack dctvol $MT dctvol-raw dctvol-fine vtk-fine; do
            case $peer in
            vtk) label="VTK FixedPointVolumeRayCast" ;;
            volpack) label="VolPack shear-warp" ;;
            dctvol) label="dctvol-render, .dcv (s = 1)" ;;
            dctvol-mt) label="dctvol-render, .dcv (s = 1), $(nproc) threads (its default)" ;;
            dctvol-raw) label="dctvol-render, raw original (not timed)" ;;
            dctvol-fine) label="dctvol-render, raw original, step 1/8, no early termination (not timed)" ;;
            vtk-fine) label="VTK, step 1/8 (not timed)" ;;
            esac
            if [ "$peer" = dctvol-raw ] || [ "$peer" = dctvol-fine ] || [ "$peer" = vtk-fine ]; then
                img="$W/out/$name-$t-$peer-0000.png"
                first="-"; cpu="-"; pf="-"; rss="-"
            else
                img="$W/out/$name-$t-$peer-first-1-0000.png"
                if [ "$peer" = dctvol ] && [ "$DCTVOL_FRAMES" = 0 ]; then
                    first=$(for r in $(seq 1 "$REPS"); do kv "$W/log/$name-$t-$peer-first-$r.stat.0" wall_s; done | minmed | tr ' ' /)
                else
                    first=$(for r in $(seq 1 "$REPS"); do kv "$W/log/$name-$t-$peer-first-$r.stat" wall_s; done | minmed | tr ' ' /)
                fi
                cpu=$(for r in $(seq 1 "$REPS"); do awk '$1 == "user_s:" || $1 == "sys_s:" { c += $2 } END { print c }' \
                    "$W/log/$name-$t-$peer-first-$r.stat"; done | minmed | cut -d' ' -f2)
                pf=$(frame_times "$W"/log/"$name-$t-$peer"-orbit-*.log | minmed | tr ' ' /)
                rss=$(for r in $(seq 1 "$REPS"); do awk '$1 == "maxrss_kb:" { print $2 }' "$W/log/$name-$t-$peer-first-$r.stat"; done |
                    sort -g | tail -1 | awk '{ printf "%.1f", $1 / 1024 }')
                rss="$rss / $(for r in $(seq 1 "$REPS"); do awk '$1 == "maxrss_kb:" { print $2 }' "$W/log/$name-$t-$peer-orbit-$r.stat"; done |
                    sort -g | tail -1 | awk '{ printf "%.1f", $1 / 1024 }')"
            fi
            ppre=$("$PB/imgstat" psnr "$rpre" "$img" | kv /dev/stdin psnr_db)
            ppost=$("$PB/imgstat" psnr "$rpost" "$img" | kv /dev/stdin psnr_db)
            say "| $label | $first | $cpu | $pf | $rss | $ppre | $ppost |"
            [ "$peer" = dctvol-fine ] && check "$name $t: dctvol at the reference's step vs the pre-classified reference, dB" "$ppre" ">=" 50
            if [ "$peer" = dctvol-mt ]; then
                # the threads change no pixel: the turntables' PNGs byte for byte
                nd=0
                for f in "$W"/out/"$name-$t"-dctvol-orbit-1-*.png; do
                    cmp -s "$f" "${f/-dctvol-orbit-/-dctvol-mt-orbit-}" || nd=$((nd + 1))
                done
                check "$name $t: turntable PNGs that differ between --threads 1 and $(nproc) threads" "$nd" "<=" 0
            fi
        done
        echo "  ($(( $(date +%s) - T_START )) s so far)"
    done
    # alignment: silhouettes at two views
    az2=$(awk -v a="$AZ0" 'BEGIN { print a + 90 }')
    for az in "$AZ0" "$az2"; do
        apre=$(ref "$name" "$file" "$dims" "$type" "$bits" "$sp" silhouette "$az" pre)
        apost=$(ref "$name" "$file" "$dims" "$type" "$bits" "$sp" silhouette "$az" post)
        need "$apre"
        need "$apost"
        for peer in vtk volpack dctvol dctvol-fine; do
            tag="$name-silhouette-$peer-$az"
            if [ "$peer" = dctvol-fine ]; then # dctvol at the references' step, no early termination
                # shellcheck disable=SC2086
                "$BIN/dctvol-render" "$W/vol/$name.dcv" "$W/out/$tag-0000.png" $DT --tf "$W/tf/silhouette.tf" \
                    --view "$az,$EL" --size "$SIZE" --step 0.125 --termination 1 >/dev/null || exit 1
            else
                AZ0_SAVE=$AZ0
                AZ0=$az
                run_peer "$peer" "$name" "$file" "$dims" "$type" "$bits" "$sp" silhouette 1 "$tag"
                AZ0=$AZ0_SAVE
            fi
            for m in pre post; do
                r=$apre
                [ $m = post ] && r=$apost
                "$PB/imgstat" align "$r" "$W/out/$tag-0000.png" >"$W/log/$tag-$m.align"
                a="$W/log/$tag-$m.align"
                ALIGN="$ALIGN
| $name | $az | $peer | $m | $(kv "$a" mask_ref) / $(kv "$a" mask_img) | $(kv "$a" iou) | $(kv "$a" centroid_dx), $(kv "$a" centroid_dy) | $(kv "$a" shift_dx), $(kv "$a" shift_dy) | $(sed -n 's/^bbox_ref: //p' "$a") / $(sed -n 's/^bbox_img: //p' "$a") |"
                own=pre
                [ "$peer" = vtk ] && own=post
                lim=0.25
                [ "$peer" = volpack ] && lim=0.5
                if [ $m = $own ]; then
                    check "$name az $az: $peer's silhouette shift from the $m-classified reference, x px" "$(kv "$a" shift_dx)" "<=" $lim
                    check "$name az $az: $peer's silhouette shift from the $m-classified reference, y px" "$(kv "$a" shift_dy)" "<=" $lim
                fi
            done
        done
    done
done
say ""
say "#### Alignment: opaque white surface at 0.12-0.125 of the value range, no shading, elevation $EL"
say ""
say "Silhouette = pixels of luminance >= 128. Offsets in pixels of the peer's picture from the reference's (x right, y down);"
say "shift = the displacement that best matches the pictures (1/16 pixel steps). Compare a peer with the reference of its own model:"
say "VTK post-classified, VolPack and dctvol pre-classified. dctvol-fine: dctvol-render at the references' step (1/8), no early termination."
say ""
say "| volume | azimuth | renderer | ref model | silhouette pixels ref / peer | IoU | centroid dx, dy | best shift dx, dy | bbox ref / peer (x0 y0 x1 y1) |"
say "|---|---|---|---|---|---|---|---|---|"
echo "$ALIGN" | sed '/^$/d' | tee -a "$RES"
say ""
echo "$CHECKS" | sed '/^$/d' | tee -a "$RES"
say ""
say "bench-peers: $(( $(date +%s) - T_START )) s; pictures in $W/out, references in $W/ref, logs in $W/log"
if [ "$FAILED" != 0 ]; then
    echo "bench-peers: a check FAILED (above)" >&2
    exit 1
fi
