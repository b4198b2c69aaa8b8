#!/usr/bin/env python3
"""tests/hostile_http.py - a hostile HTTP server for tests/test_http.sh (issue 13).

Listens on 127.0.0.1 only, at a free port it prints on its first line, and serves FILE (a real
.dcv) badly, as the path of each request says:

  /slow-body      a correct 206 answer whose body comes one byte every 0.5 s
  /slow-headers   the status line, then one header line every 0.5 s, never ending
  /continue       "HTTP/1.1 100 Continue" every 0.2 s, never a final answer
  /lie-range      206 with the right length but a Content-Range for other bytes
  /more           206 without Content-Length whose body (ended by closing) is longer than asked
  /redirect       302 to /lie-range on this server
  /ok             a correct 206 (to check that the server itself works)

Ends by itself after LIFETIME seconds (default 120), so a test that dies cannot leave it running.
Standard library only.
"""
import os
import re
import socket
import sys
import threading
import time


def main():
    path = sys.argv[1]
    lifetime = float(sys.argv[2]) if len(sys.argv) > 2 else 120.0
    data = open(path, "rb").read()
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(16)
    print(srv.getsockname()[1], flush=True)
    deadline = time.time() + lifetime

    def answer(conn):
        conn.settimeout(lifetime)
        buf = b""
        try:
            while True:
                while b"\r\n\r\n" not in buf:
                    chunk = conn.recv(4096)
                    if not chunk:
                        return
                    buf += chunk
                head, buf = buf.split(b"\r\n\r\n", 1)
                lines = head.decode("latin-1").split("\r\n")
                target = lines[0].split(" ")[1] if len(lines[0].split(" ")) > 1 else "/"
                m = re.search(r"(?im)^range:\s*bytes=(\d+)-(\d+)", head.decode("latin-1"))
                first, last = (int(m.group(1)), int(m.group(2))) if m else (0, len(data) - 1)
                last = min(last, len(data) - 1)
                body = data[first:last + 1]
                mode = target.rsplit("/", 1)[-1]

                def head206(cr_first=first, cr_last=last, length=len(body)):
                    return ("HTTP/1.1 206 Partial Content\r\nContent-Type: application/octet-stream\r\n"
                            "Content-Range: bytes %d-%d/%d\r\nContent-Length: %d\r\n\r\n"
                            % (cr_first, cr_last, len(data), length)).encode()

                if mode == "slow-body":
                    conn.sendall(head206())
                    for b in body:
                        conn.sendall(bytes([b]))
                        time.sleep(0.5)
                elif mode == "slow-headers":
                    conn.sendall(b"HTTP/1.1 206 Partial Content\r\n")
                    k = 0
                    while time.time() < deadline:
                        conn.sendall(b"X-Slow-%d: 1\r\n" % k)
                        k += 1
                        time.sleep(0.5)
                    return
                elif mode == "continue":
                    while time.time() < deadline:
                        conn.sendall(b"HTTP/1.1 100 Continue\r\n\r\n")
                        time.sleep(0.2)
                    return
                elif mode == "lie-range":
                    shift = 7 if first + 7 + len(body) <= len(data) else -7
                    conn.sendall(head206(first + shift, last + shift))
                    conn.sendall(data[first + shift:last + shift + 1])
                elif mode == "more":
                    # no Content-Length: the body ends when the connection closes, and it
                    # carries 64 bytes more than the range asked for
                    conn.sendall(("HTTP/1.1 206 Partial Content\r\nContent-Range: bytes %d-%d/%d\r\n"
                                  "Connection: close\r\n\r\n" % (first, last, len(data))).encode())
                    conn.sendall(body + b"\0" * 64)
                    return
                elif mode == "redirect":
                    conn.sendall(("HTTP/1.1 302 Found\r\nLocation: http://127.0.0.1:%d/lie-range\r\n"
                                  "Content-Length: 0\r\n\r\n" % srv.getsockname()[1]).encode())
                else:
                    conn.sendall(head206())
                    conn.sendall(body)
        except (OSError, ValueError):
            return
        finally:
            conn.close()

    srv.settimeout(1.0)
    while time.time() < deadline:
        try:
            conn, _ = srv.accept()
        except socket.timeout:
            continue
        threading.Thread(target=answer, args=(conn,), daemon=True).start()
    srv.close()
    os._exit(0)


if __name__ == "__main__":
    main()
