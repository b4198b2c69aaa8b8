#!/bin/bash
# compare_encoders.sh - byte identity of two builds of the encoder tools.
#
#   bash tests/compare_encoders.sh REF_BIN NEW_BIN [DATA_DIR] [OUT_DIR]
#
# Runs dctvol-compress (the shared volumes of DATA_DIR, default
# ../shared/data, at s = 0.5, 1, 2, 8 and with --qbits 12) and dctvol-phantom
# (odd shapes, every type, several bit depths and scales, both kinds) from
# REF_BIN and from NEW_BIN, and compares the .dcv files with cmp and the
# printed statistics with diff. NEW_BIN's tools get NEW_ARGS (e.g.
# "--threads 2") when set. Not part of make test (it needs the shared data
# and a reference build); used to show that a change of the encoder leaves
# its files unchanged. Exit 0 when every file is identical.
set -u
REF=${1:?REF_BIN} NEW=${2:?NEW_BIN} DATA=${3:-../shared/data} OUT=${4:-/tmp/dctvol-compare-encoders}
NEW_ARGS=${NEW_ARGS:-}
mkdir -p "$OUT/ref" "$OUT/new"
fail=0 n=0

# run NAME TOOL ARGS... (@ is replaced by the output directory)
run() {
    local name=$1 tool=$2
    shift 2
    local a=() b=() x
    for x in "$@"; do a+=("${x//@/$OUT/ref}"); b+=("${x//@/$OUT/new}"); done
    "$REF/dctvol-$tool" "${a[@]}" >"$OUT/ref/$name.txt" 2>&1 || { echo "FAIL ref $name"; fail=1; return; }
    # shellcheck disable=SC2086
    "$NEW/dctvol-$tool" "${b[@]}" $NEW_ARGS >"$OUT/new/$name.txt" 2>&1 || { echo "FAIL new $name"; cat "$OUT/new/$name.txt"; fail=1; return; }
    n=$((n + 1))
    if ! cmp -s "$OUT/ref/$name.dcv" "$OUT/new/$name.dcv"; then
        echo "DIFFERENT $name.dcv"; fail=1
    fi
    # the phantom tool prints its workspace, which depends on --threads
    sed -e "s|$OUT/ref|OUT|g" -e 's/; workspace [0-9]* bytes//' "$OUT/ref/$name.txt" >"$OUT/ref/$name.stats"
    sed -e "s|$OUT/new|OUT|g" -e 's/; workspace [0-9]* bytes//' "$OUT/new/$name.txt" >"$OUT/new/$name.stats"
    if ! diff -q "$OUT/ref/$name.stats" "$OUT/new/$name.stats" >/dev/null; then
        echo "stats differ: $name"; diff "$OUT/ref/$name.stats" "$OUT/new/$name.stats"
    fi
}

vol() { # name file dims type bits
    local name=$1 f=$DATA/$2 dims=$3 type=$4 bits=$5 s
    [ -f "$f" ] || { echo "skip $name: no $f"; return; }
    for s in 0.5 1 2 8; do
        run "$name-s$s" compress "$f" "@/$name-s$s.dcv" --dims "$dims" --type "$type" --bits "$bits" --scale "$s"
    done
    run "$name-q12-s1" compress "$f" "@/$name-q12-s1.dcv" --dims "$dims" --type "$type" --bits "$bits" --qbits 12
    run "$name-q12-s8" compress "$f" "@/$name-q12-s8.dcv" --dims "$dims" --type "$type" --bits "$bits" --qbits 12 --scale 8
}
vol pelvis pelvis_512x512x150_u16.raw 512x512x150 u16 12
vol cthead cthead8_256x256x99_u8.raw 256x256x99 u8 8
vol mri mri_ch2_181x217x181_u8.raw 181x217x181 u8 8

ph() { # name args...
    local name=$1
    shift
    run "$name" phantom "@/$name.dcv" "$@"
}
ph p-u8-37x33x35 --dims 37x33x35 --type u8
ph p-u8b5-7x13x2 --dims 7x13x2 --type u8 --bits 5 --scale 0.5
ph p-u8-1x1x1 --dims 1x1x1 --type u8
ph p-u16b10-3x2x1 --dims 3x2x1 --bits 10
ph p-u16b12-61x30x9 --dims 61x30x9 --scale 2
ph p-u16b16-100x70x65 --dims 100x70x65 --bits 16
ph p-u16b16-50x41x39-smin --dims 50x41x39 --bits 16 --scale 0.015625
ph p-u16b12-45x38x33-smax --dims 45x38x33 --scale 1024
ph p-i16b16-37x33x35 --dims 37x33x35 --type i16 --bits 16
ph p-i16b12-30x61x9 --dims 30x61x9 --type i16 --scale 4
ph p-ct-u16b12-97x89x67 --dims 97x89x67 --kind ct --scale 0.5
ph p-ct-u16b12-129x120x61 --dims 129x120x61 --kind ct
ph p-ct-i16b16-58x59x60 --dims 58x59x60 --kind ct --type i16 --bits 16 --scale 0.25
ph p-ct-u8-33x1x40 --dims 33x1x40 --kind ct --type u8
ph p-ct-u16b14-200x3x2 --dims 200x3x2 --kind ct --bits 14 --noise 200 --seed 7
ph p-ct-u16b12-64x64x64-n0 --dims 64x64x64 --kind ct --noise 0 --scale 8
echo "compare_encoders: $n runs, $([ $fail -eq 0 ] && echo 'every .dcv identical' || echo FAILED)"
exit $fail
