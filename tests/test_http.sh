#!/usr/bin/env bash
# tests/test_http.sh - the tools over http:// from a private nginx
# (examples/tool_http.c, docs/REMOTE.md).
#
# Run from the repository root after `make tools`:   bash tests/test_http.sh
# (or `make test-http`). BIN=dir selects the tool binaries (default build),
# NGINX the server binary (default: nginx on PATH, else /usr/sbin/nginx).
#
# Starts its own nginx (not the system service): a configuration in a
# temporary directory, listening on 127.0.0.1 at a free port, single process
# (master_process off, so it runs as whoever runs the test, root or not),
# logs and pid there; killed on exit. It serves .dcv files made by
# dctvol-phantom and checks that info, slice and render over http:// give
# the same output as on the local file; that one connection serves every
# request and nginx logs as many requests as the tool counts; that without
# read-ahead exactly the bytes the decoder reads are fetched (the render's
# bytes_read plus the header and tables, from dctvol-info) and a zoomed view
# fetches less than the file; and that a 404, a server that ignores Range,
# a refused connection, a file that is not a .dcv, a truncated file, a
# server killed or stopped (SIGSTOP) in the middle of a throttled render and
# a file replaced on the server during a render each fail cleanly: non-zero
# exit within the time limit, the specific message, no output file left.
# Prints one line per check and "N passed, M failed"; exits non-zero when
# anything failed (2 when nginx or the tools are missing).
set -eu

BIN=${BIN:-build}
P="$BIN/dctvol"
for t in phantom info slice render; do
    if [ ! -x "$P-$t" ]; then
        echo "test_http.sh: $P-$t missing (run make tools first)" >&2
        exit 2
    fi
done
NGINX=${NGINX:-$(command -v nginx 2>/dev/null || echo /usr/sbin/nginx)}
if [ ! -x "$NGINX" ]; then
    echo "test_http.sh: nginx not found (Debian: apt-get install nginx, or set NGINX)" >&2
    exit 2
fi
if "$P-info" http://127.0.0.1:1/x.dcv 2>&1 | grep -q "built without HTTP support"; then
    echo "test_http.sh: $BIN was built without HTTP support (libcurl4-openssl-dev, HTTP=1)" >&2
    exit 2
fi

W=$(mktemp -d "${TMPDIR:-/tmp}/dctvol-http.XXXXXX")
NG="$W/nginx"
mkdir -p "$NG/www/slow" "$NG/www/norange" "$NG/tmp"
NGPID=
# nginx runs disowned (no job messages from bash); it is waited for by polling.
gone() {
    local k
    for k in $(seq 50); do
        if ! kill -0 "$1" 2>/dev/null; then return 0; fi
        sleep 0.1
    done
    return 1
}
stop_nginx() {
    if [ -n "$NGPID" ]; then
        kill -CONT "$NGPID" 2>/dev/null || true
        kill "$NGPID" 2>/dev/null || true
        gone "$NGPID" || kill -9 "$NGPID" 2>/dev/null || true
        NGPID=
    fi
}
trap 'stop_nginx; rm -rf "$W"' EXIT
pass=0
fail=0

ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() {
    fail=$((fail + 1))
    echo "FAIL $1"
    if [ -s "$W/err" ]; then sed 's/^/     | /' "$W/err" | head -n 5; fi
}

# key FILE KEY: the value of "KEY: value" in FILE.
key() { sed -n "s/^$2: //p" "$1" | head -n 1; }

# start_nginx: a private nginx on a free port; sets PORT, NGPID and U.
start_nginx() {
    local try k
    for try in 1 2 3 4 5 6 7 8 9 10; do
        PORT=$((20000 + (RANDOM * 32768 + RANDOM) % 40000))
        cat >"$NG/nginx.conf" <<EOF
daemon off;
master_process off;
worker_processes 1;
pid $NG/nginx.pid;
error_log $NG/error.log info;
events { worker_connections 64; }
http {
    access_log $NG/access.log;
    client_body_temp_path $NG/tmp/body;
    proxy_temp_path $NG/tmp/proxy;
    fastcgi_temp_path $NG/tmp/fastcgi;
    uwsgi_temp_path $NG/tmp/uwsgi;
    scgi_temp_path $NG/tmp/scgi;
    default_type application/octet-stream;
    keepalive_requests 1000000;
    keepalive_timeout 60s;
    server {
        listen 127.0.0.1:$PORT;
        root $NG/www;
        location /slow/ { limit_rate 2k; }
        location /norange/ { max_ranges 0; }
    }
}
EOF
        "$NGINX" -p "$NG" -c "$NG/nginx.conf" -e "$NG/error.log" </dev/null >>"$NG/stdout" 2>&1 &
        NGPID=$!
        disown "$NGPID"
        for k in $(seq 50); do
            if ! kill -0 "$NGPID" 2>/dev/null; then break; fi
            if (exec 3<>"/dev/tcp/127.0.0.1/$PORT") 2>/dev/null; then
                U="http://127.0.0.1:$PORT"
                return 0
            fi
            sleep 0.1
        done
        stop_nginx
    done
    echo "test_http.sh: cannot start nginx:" >&2
    tail -n 5 "$NG/error.log" >&2 || true
    exit 2
}

log_lines() { if [ -f "$NG/access.log" ]; then wc -l <"$NG/access.log"; else echo 0; fi; }

# same NAME A B: files byte-identical.
same() { if cmp -s "$2" "$3"; then ok "$1"; else bad "$1: $2 and $3 differ"; fi; }

# must_fail NAME TOOL PATTERN OUTPUT LIMIT CMD...: non-zero exit within
# LIMIT seconds, the first line of stderr "dctvol-TOOL: URL: ..." matching
# PATTERN (grep -E), at most one more line (the tool's own, naming the
# failed read), and OUTPUT (if not "-") absent with any temporary
# ".OUTPUT.*" beside it.
must_fail() {
    local name=$1 tool=$2 pattern=$3 output=$4 limit=$5 rc=0 t0 t1
    shift 5
    if [ "$output" != - ]; then rm -f "$output"; fi
    t0=$(date +%s.%N)
    "$@" >"$W/out" 2>"$W/err" || rc=$?
    t1=$(date +%s.%N)
    if [ "$rc" -eq 0 ]; then bad "$name: exit status 0"; return; fi
    if [ "$rc" -gt 2 ]; then bad "$name: exit status $rc (crash?)"; return; fi
    if [ "$(wc -l <"$W/err")" -ne 1 ]; then bad "$name: stderr is not one line"; return; fi
    if grep -vq "^dctvol-$tool: " "$W/err"; then bad "$name: message format"; return; fi
    if ! head -n 1 "$W/err" | grep -Eq -- "$pattern"; then bad "$name: message lacks /$pattern/"; return; fi
    if awk -v a="$t0" -v b="$t1" -v l="$limit" 'BEGIN { exit !(b - a > l) }'; then
        bad "$name: took $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s > $limit s"
        return
    fi
    if [ "$output" != - ]; then
        if [ -e "$output" ]; then bad "$name: $output left behind"; return; fi
        for tmp in "$(dirname "$output")/.$(basename "$output")".*; do
            if [ -e "$tmp" ]; then bad "$name: temporary file $tmp left behind"; return; fi
        done
    fi
    ok "$name ($(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s: $(head -n 1 "$W/err" | sed 's/^[^:]*: [^ ]*: //' | cut -c1-70))"
}

# ---- inputs: a phantom, served as p.dcv, slow/p.dcv and norange/p.dcv -----------
D=96x80x70
"$P-phantom" "$W/p.dcv" --dims $D --scale 1 --quiet
cp "$W/p.dcv" "$NG/www/p.dcv"
cp "$W/p.dcv" "$NG/www/slow/p.dcv"
cp "$W/p.dcv" "$NG/www/norange/p.dcv"
head -c 3000 "$W/p.dcv" >"$NG/www/cut.dcv"
for k in $(seq 40); do echo "not a volume, a text file longer than a .dcv header"; done >"$NG/www/text.dcv"
SIZE=$(wc -c <"$W/p.dcv")
start_nginx
echo "nginx $("$NGINX" -v 2>&1 | sed 's/.*\///') on $U (pid $NGPID), $SIZE-byte test file"

# ---- same output as the local file ---------------------------------------------------
for opt in --summary --check ""; do
    if "$P-info" "$U/p.dcv" $opt >"$W/i1" 2>"$W/err" && "$P-info" "$W/p.dcv" $opt >"$W/i2" 2>>"$W/err" &&
        sed -i "s|$U/p.dcv|IN|" "$W/i1" && sed -i "s|$W/p.dcv|IN|" "$W/i2" && cmp -s "$W/i1" "$W/i2"; then
        ok "info ${opt:-(all macro-blocks)}: same output over http:// as on the file"
    else
        bad "info ${opt:-(all macro-blocks)}: outputs differ"
    fi
done
for ax in x:40 y:17 z:69; do
    "$P-slice" "$U/p.dcv" "$W/s1.png" --axis ${ax%:*} --index ${ax#*:} 2>"$W/err" || true
    "$P-slice" "$W/p.dcv" "$W/s2.png" --axis ${ax%:*} --index ${ax#*:} 2>>"$W/err" || true
    same "slice --axis ${ax%:*} --index ${ax#*:}: same PNG over http://" "$W/s1.png" "$W/s2.png"
done
R="--size 96x80 --view 30,20"
for pr in phantom ct-bone-skin mip; do
    for ra in 0 4096 65536; do
        n0=$(log_lines)
        DCTVOL_HTTP_READAHEAD=$ra "$P-render" "$U/p.dcv" "$W/r1.png" --preset $pr $R --stats >"$W/st1" 2>"$W/err" || true
        n1=$(log_lines)
        "$P-render" "$W/p.dcv" "$W/r2.png" --preset $pr $R --stats >"$W/st2" 2>>"$W/err" || true
        same "render --preset $pr (read-ahead $ra): same PNG over http://" "$W/r1.png" "$W/r2.png"
        grep -Ev '^(time_ms|http_)' "$W/st1" >"$W/k1" || true
        grep -Ev '^time_ms' "$W/st2" >"$W/k2" || true
        same "render --preset $pr (read-ahead $ra): same --stats counters" "$W/k1" "$W/k2"
        req=$(key "$W/st1" http_requests)
        if [ "$(key "$W/st1" http_connections)" = 1 ] && [ "$req" = $((n1 - n0)) ] && [ "$req" -ge 2 ]; then
            ok "render --preset $pr (read-ahead $ra): $req requests on 1 connection, as nginx logged"
        else
            bad "render --preset $pr (read-ahead $ra): $req requests, $(key "$W/st1" http_connections) connections, nginx logged $((n1 - n0))"
        fi
    done
done

# ---- bytes fetched -------------------------------------------------------------------------
# Without read-ahead, one thread: the render's bytes_read (macro-blocks and
# index entries) plus the header and tables that the decoder read at open
# (dctvol-info's "header+tables 0 (N bytes)"), nothing else. With workers the
# pool opens the file once more (its workers share that one open), so at most
# one more header and tables.
# (--fit volume: the default --fit content reads every index entry first, to frame the content)
HT=$("$P-info" "$W/p.dcv" --summary | sed -n 's/.*header+tables 0 (\([0-9]*\) bytes).*/\1/p')
for v in "--view 30,20 --fit volume" "--view 200,-40 --zoom 3 --fit volume" "--view 90,0 --no-skip --fit volume"; do
    DCTVOL_HTTP_READAHEAD=0 "$P-render" "$U/p.dcv" "$W/b.png" --preset ct-bone-skin --size 96x80 $v \
        --threads 1 --stats >"$W/st1" 2>"$W/err" || true
    br=$(key "$W/st1" bytes_read)
    hb=$(key "$W/st1" http_bytes)
    if [ -n "$br" ] && [ -n "$HT" ] && [ "$hb" = $((br + HT)) ]; then
        ok "render $v, no read-ahead: fetched $hb bytes = bytes_read $br + header and tables $HT"
    else
        bad "render $v, no read-ahead: fetched ${hb:-?} bytes, bytes_read ${br:-?} + $HT"
    fi
    DCTVOL_HTTP_READAHEAD=0 "$P-render" "$U/p.dcv" "$W/b.png" --preset ct-bone-skin --size 96x80 $v \
        --threads 3 --stats >"$W/st1" 2>"$W/err" || true
    br3=$(key "$W/st1" bytes_read)
    hb3=$(key "$W/st1" http_bytes)
    # (the workers may read a few macro-blocks that one thread culls: a
    # worker tests for terminated rays while earlier blocks are in flight)
    if [ -n "$hb3" ] && [ "$br3" -ge "$br" ] && [ $((hb3 - br3)) -gt "$HT" ] && [ $((hb3 - br3)) -le $((2 * HT)) ]; then
        ok "render $v, 3 workers: fetched $hb3 bytes <= bytes_read $br3 + 2 x $HT (one more open)"
    else
        bad "render $v, 3 workers: fetched ${hb3:-?} bytes, bytes_read ${br3:-?} (1 thread: $br) + 2 x $HT"
    fi
done
DCTVOL_HTTP_READAHEAD=0 "$P-render" "$U/p.dcv" "$W/b.png" --preset ct-bone-skin --size 96x80 \
    --view 200,-40 --zoom 5 --pan 30,20 --fit volume --stats >"$W/st1" 2>"$W/err" || true
hb=$(key "$W/st1" http_bytes)
if [ -n "$hb" ] && [ "$hb" -lt $((SIZE * 3 / 4)) ] && [ "$(key "$W/st1" mb_culled)" -gt 0 ]; then
    ok "zoomed view: fetched $hb of $SIZE bytes ($(key "$W/st1" mb_culled) macro-blocks culled)"
else
    bad "zoomed view: fetched ${hb:-?} of $SIZE bytes, not less than 3/4"
fi
# With the cache (its pages hold the whole index and DC sections of this
# file; the AC data is fetched exactly, repeats served from 8 buffers): at
# most the file, plus the first request (the 256-byte fixed header).
"$P-render" "$U/p.dcv" "$W/b.png" --preset ct-bone-skin $R --stats >"$W/st1" 2>"$W/err" || true
hb=$(key "$W/st1" http_bytes)
if [ -n "$hb" ] && [ "$hb" -le $((SIZE + 256)) ]; then
    ok "read-ahead: fetched $hb bytes <= file $SIZE + 256 in $(key "$W/st1" http_requests) requests"
else
    bad "read-ahead: fetched ${hb:-?} bytes, file $SIZE + 256"
fi

# ---- server errors: one clear message, no output -------------------------------------------
must_fail "404" render '"HTTP/1.1 404 Not Found"' "$W/e.png" 5 \
    "$P-render" "$U/nothing.dcv" "$W/e.png" $R
must_fail "info: 404" info '"HTTP/1.1 404 Not Found"' - 5 "$P-info" "$U/nothing.dcv"
must_fail "server ignores Range (max_ranges 0)" render 'ignores Range requests' "$W/e.png" 5 \
    "$P-render" "$U/norange/p.dcv" "$W/e.png" $R
must_fail "slice: server ignores Range" slice 'ignores Range requests' "$W/e.png" 5 \
    "$P-slice" "$U/norange/p.dcv" "$W/e.png" --axis z --index 3
must_fail "not a .dcv" render 'not a dctvol file' "$W/e.png" 5 "$P-render" "$U/text.dcv" "$W/e.png" $R
must_fail "truncated file" info 'truncated|outside the file' - 5 "$P-info" "$U/cut.dcv"
must_fail "bad DCTVOL_HTTP_TIMEOUT" info 'DCTVOL_HTTP_TIMEOUT: expected 1..3600' - 5 \
    env DCTVOL_HTTP_TIMEOUT=0 "$P-info" "$U/p.dcv"
must_fail "https without a server" info 'cannot connect|failed' - 10 \
    "$P-info" "https://127.0.0.1:$PORT/p.dcv"

# ---- a throttled render interrupted by the server -------------------------------------------
# slow/ sends 2 KB/s after the first 2 KB of each answer: the render (a
# few KB per macro-block) takes about half a minute; each event comes 2 s in.
TMO=3
slow_render() {
    DCTVOL_HTTP_TIMEOUT=$TMO "$P-render" "$U/slow/p.dcv" "$W/e.png" --preset ct-bone-skin $R
}
# (a) killed: the connection is closed and a new one is refused.
(sleep 2; kill -9 "$NGPID") &
bg=$!
must_fail "server killed mid-render" render 'transfer of bytes|cannot connect' "$W/e.png" $((TMO + 5)) slow_render
wait $bg
gone "$NGPID" || true
NGPID=
must_fail "server gone" info 'cannot connect' - 5 "$P-info" "$U/p.dcv"
start_nginx
# (b) stopped (SIGSTOP): the connection stays open, no byte comes.
(sleep 2; kill -STOP "$NGPID") &
bg=$!
must_fail "server stopped (SIGSTOP) mid-render" render "no data for $TMO s" "$W/e.png" $((TMO + 4)) slow_render
wait $bg
kill -CONT "$NGPID"
# (c) the file replaced by another of the same size (one byte differs, newer
# mtime, so nginx gives it another ETag) while the render runs.
cp "$W/p.dcv" "$W/q.dcv"
printf '\377' | dd of="$W/q.dcv" bs=1 seek=$((SIZE - 100)) conv=notrunc 2>/dev/null
touch -d "@$(($(date +%s) + 100))" "$W/q.dcv"
(sleep 2; cp "$W/q.dcv" "$NG/www/slow/.q" && mv "$NG/www/slow/.q" "$NG/www/slow/p.dcv") &
bg=$!
must_fail "file replaced on the server mid-render" render 'file changed on the server \(ETag' "$W/e.png" \
    $((TMO + 10)) slow_render
wait $bg
# (d) and by a shorter file.
cp "$W/p.dcv" "$NG/www/slow/p.dcv"
(sleep 2; head -c $((SIZE - 1000)) "$W/p.dcv" >"$NG/www/slow/.q" && mv "$NG/www/slow/.q" "$NG/www/slow/p.dcv") &
bg=$!
must_fail "file shortened on the server mid-render" render 'file changed on the server' "$W/e.png" \
    $((TMO + 10)) slow_render
wait $bg

# ---- a hostile server (tests/hostile_http.py, 127.0.0.1 only, ends itself after 120 s) ----------
# Each case must end within DCTVOL_HTTP_DEADLINE (here 4 s) plus a margin, with one line.
if command -v python3 >/dev/null 2>&1; then
    python3 tests/hostile_http.py "$W/p.dcv" 120 >"$W/hport" 2>"$W/herr" &
    HPID=$!
    for _ in $(seq 1 50); do [ -s "$W/hport" ] && break; sleep 0.1; done
    H="http://127.0.0.1:$(head -n 1 "$W/hport")"
    hinfo() { DCTVOL_HTTP_TIMEOUT=2 DCTVOL_HTTP_DEADLINE=4 "$P-info" "$@"; }
    hrender() { DCTVOL_HTTP_TIMEOUT=2 DCTVOL_HTTP_DEADLINE=4 "$P-render" "$@"; }
    if hinfo "$H/ok" --summary >/dev/null 2>"$W/err"; then ok "hostile server: /ok serves the file"; else bad "hostile server: /ok"; fi
    must_fail "hostile: body one byte every 0.5 s" info 'took more than 4 s.*DCTVOL_HTTP_DEADLINE' - 9 hinfo "$H/slow-body"
    must_fail "hostile: a header line every 0.5 s" info 'took more than 4 s' - 9 hinfo "$H/slow-headers"
    must_fail "hostile: endless 100 Continue" info 'took more than 4 s' - 9 hinfo "$H/continue"
    must_fail "hostile: render, body one byte every 0.5 s" render 'took more than 4 s' "$W/e.png" 9 \
        hrender "$H/slow-body" "$W/e.png" $R
    must_fail "hostile: Content-Range for other bytes" info 'asked for bytes .* the answer has bytes' - 5 hinfo "$H/lie-range"
    must_fail "hostile: more body than asked" info 'the server sent more' - 5 hinfo "$H/more"
    must_fail "hostile: a redirect (not followed)" info '302' - 5 hinfo "$H/redirect"
    must_fail "bad DCTVOL_HTTP_DEADLINE" info 'DCTVOL_HTTP_DEADLINE: expected 1..86400' - 5 \
        env DCTVOL_HTTP_DEADLINE=0 "$P-info" "$H/ok"
    kill "$HPID" 2>/dev/null || true
    wait "$HPID" 2>/dev/null || true
else
    bad "hostile server: python3 not found"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
