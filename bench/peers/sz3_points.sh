#!/usr/bin/env bash
# sz3_points.sh REFNUM - SZ3's points from ../shared/REFERENCE-NUMBERS.md
# ("Peers" tables), one line each: "VOLUME.raw eb bpv snr_db max_error", for
# the scripts that put dctvol beside them (bench_bound_peers.sh,
# bench_profiles.sh, bench/levers/levers.sh). The figures are read from the
# file, never typed into a script. Exits 1 with a message when the file is
# missing or holds no SZ3 row.
set -u
ref=${1:?usage: sz3_points.sh REFERENCE-NUMBERS.md}
if [ ! -r "$ref" ]; then
    echo "sz3_points: cannot read $ref (REFNUM=, beside the shared data)" >&2
    exit 1
fi
awk -F'|' '
    /^### / { vol = $0; sub(/^### /, "", vol); sub(/ .*/, "", vol) }
    /^\| SZ3 \|/ && vol != "" {
        eb = $3; gsub(/[ eb=]/, "", eb)
        bpv = $4; snr = $5; me = $6
        gsub(/ /, "", bpv); gsub(/ /, "", snr); gsub(/ /, "", me)
        print vol ".raw", eb, bpv, snr, me; n++
    }
    END { if (!n) { print "sz3_points: no SZ3 row in " FILENAME > "/dev/stderr"; exit 1 } }' "$ref"
