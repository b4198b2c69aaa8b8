#!/usr/bin/env bash
# levers.sh - `make bench-levers` (mk/peers.mk): what each change the issue 15
# notes plan for a later format would buy against SZ3's points, estimated from
# today's files (no such format exists yet; these are models, not files):
#   now         --profile mse files as they are;
#   index24     the index entry at 24 bytes instead of 48 (offsets, sizes, CRCs,
#               range packed: the per-macro-block cost that dominates the lowest rates);
#   +ctxAC      and the AC section coded by the context model of ac_model.c
#               (adaptive binary arithmetic coding, models reset per macro-block,
#               initialised from the volume's frequencies);
#   +nooverlap  and every voxel coded once (macro-blocks on a 32-voxel stride
#               instead of 29: the file's macro-block data and index scaled by
#               29^3 / 32^3, the share of new voxels per macro-block; the SNR
#               taken as unchanged).
# For each, the mse sweep's SNR at SZ3's bpv (log bpv, linear dB) minus SZ3's
# (REFERENCE-NUMBERS.md "Peers", read by bench/peers/sz3_points.sh). Environment: BIN, DATA, REFNUM, LEV_DIR, ACM
# (the ac_model binary).
set -u
BIN=${BIN:-build}
DATA=${DATA:-../shared/data}
REFNUM=${REFNUM:-$DATA/../REFERENCE-NUMBERS.md}
W=${LEV_DIR:-$BIN/levers}
ACM=${ACM:-$BIN/levers-bin/ac_model}
mkdir -p "$W"
: >"$W/sweep.txt"
bash "$(dirname "$0")/../peers/sz3_points.sh" "$REFNUM" >"$W/sz3.txt" || exit 1
vols="mri mri_ch2_181x217x181_u8.raw 181x217x181 u8 --qbits=12
ct cthead8_256x256x99_u8.raw 256x256x99 u8 --qbits=12
pel pelvis_512x512x150_u16.raw 512x512x150 u16 --bits=12"
echo "$vols" | while read -r key f dims ty opt; do
    if [ ! -r "$DATA/$f" ]; then echo "bench-levers: cannot read $DATA/$f: point DATA= at the shared volumes" >&2; exit 1; fi
    for s in 0.25 0.5 1 2 4 8 16 32 64 128 256; do
        "$BIN/dctvol-compress" "$DATA/$f" "$W/x.dcv" --dims "$dims" --type "$ty" ${opt/=/ } --scale "$s" \
            --profile mse >"$W/log" || exit 1
        snr=$(awk '/^  SNR/ { print $2 }' "$W/log")
        sec=$("$BIN/dctvol-info" "$W/x.dcv" | grep '^sections' | tr -d '(),' | awk '{ print $4, $8, $12, $16 }')
        acm=$("$ACM" "$W/x.dcv" | awk '{ print $10 }')
        echo "$key $s $snr $sec $acm $dims $f" >>"$W/sweep.txt"
    done
done || exit 1
python3 - "$W/sweep.txt" "$W/sz3.txt" <<'PY' | tee "$W/results.md"
import math, sys
files, sz3, rows = {}, {}, {}
for line in open(sys.argv[1]):
    files[line.split()[9]] = line.split()[0]
for line in open(sys.argv[2]):
    f, eb, b, d, me = line.split()
    if f in files:
        sz3.setdefault(files[f], []).append((float(b), float(d)))
for line in open(sys.argv[1]):
    k, s, snr, h, idx, dc, ac, acm, dims, _ = line.split()
    x, y, z = map(int, dims.split('x'))
    rows.setdefault(k, []).append((float(snr), int(h), int(idx), int(dc), int(ac), int(acm), x * y * z))
ov = (29 / 32) ** 3
models = [('now', lambda h, i, d, a, am: h + i + d + a),
          ('index24', lambda h, i, d, a, am: h + i / 2 + d + a),
          ('+ctxAC', lambda h, i, d, a, am: h + i / 2 + d + am),
          ('+nooverlap', lambda h, i, d, a, am: h + (i / 2 + d + am) * ov)]
def at(pts, b):
    pts = sorted(pts)
    for (b0, d0), (b1, d1) in zip(pts, pts[1:]):
        if b0 <= b <= b1:
            t = (math.log(b) - math.log(b0)) / (math.log(b1) - math.log(b0))
            return d0 + t * (d1 - d0)
    return None
print('| volume | model | ' + ' | '.join('at SZ3 point %d' % (i + 1) for i in range(4)) + ' |')
print('|---|---|---|---|---|---|')
for k in ('ct', 'mri', 'pel'):
    print('| %s | SZ3 bpv, dB | %s |' % (k, ' | '.join('%.4f, %.2f' % p for p in sz3[k])))
    for name, f in models:
        pts = [(8 * f(h, i, d, a, am) / n, snr) for snr, h, i, d, a, am, n in rows[k]]
        cells = []
        for b, ds in sz3[k]:
            v = at(pts, b)
            cells.append('-' if v is None else '%+.2f' % (v - ds))
        print('| %s | %s | %s |' % (k, name, ' | '.join(cells)))
PY
