"""A remote supervisor over the websocket API (docs/protocol.md), in plain Python.

It connects as a supervisor, says it is watching with a heartbeat every half second, and answers
each proposal it is shown: "do it" for speech, "not now" for the rest. With no ``--url`` it first
teaches a robot in simulation (``sandtray simulate --memory``), then starts ``sandtray serve`` on
that memory itself (one short round, ten times real time) and stops when the session ends; give
``--url ws://HOST:PORT/?token=...`` to supervise a server that is already running.

    python examples/04_remote_client.py [--url URL]
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


@contextmanager
def local_server() -> Iterator[str]:
    """``sandtray serve`` on a free port with a taught memory, for one short round at 10x; yields
    its URL."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tempfile.mkdtemp(prefix="sandtray-remote-")
    sandtray = [sys.executable, "-m", "sandtray.cli"]
    memory = ["--memory", f"{out}/memory.npz"]
    teach = [*sandtray, "simulate", "--rounds", "2", "--quiet", "--out", f"{out}/taught", *memory]
    subprocess.run(teach, check=True, stdout=subprocess.DEVNULL)
    cmd = [*sandtray, "serve", "--api-port", str(port), "--rounds", "1", "--speed", "10", *memory]
    cmd += ["--out", f"{out}/served"]
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = f"ws://127.0.0.1:{port}/"
        deadline = time.monotonic() + 30
        while True:  # until the server accepts connections
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    why = server.stderr.read() if server.stderr else ""
                    raise SystemExit(f"sandtray serve did not start: {why}") from None
                time.sleep(0.1)
        yield url
    finally:
        server.terminate()
        server.wait(timeout=30)


def supervise(url: str) -> dict[str, int]:
    counts = {"proposals": 0, "do_it": 0, "skip": 0, "late": 0, "errors": 0}
    with connect(url) as ws:
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "supervisor", "name": "example"}))
        beat = 0.0
        while True:
            if time.monotonic() - beat > 0.5:  # the interlock's evidence that someone watches
                ws.send(json.dumps({"v": 1, "type": "heartbeat"}))
                beat = time.monotonic()
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except ConnectionClosed:
                return counts
            msg = json.loads(frame)
            if msg["type"] == "error" and msg.get("code") == "not_on_screen":
                counts["late"] += 1  # it left the screen (e.g. the round ended) before the answer
            elif msg["type"] == "error":
                counts["errors"] += 1
                print("error:", msg.get("code"), msg.get("message"))
            if msg["type"] != "event":
                continue
            event = msg["event"]
            if event["type"] == "proposal":
                counts["proposals"] += 1
                speech = ":" not in event["action"]
                answer = "do_it" if speech else "skip"
                counts[answer] += 1
                ws.send(
                    json.dumps(
                        {"v": 1, "type": "respond", "proposal": event["id"], "response": answer}
                    )
                )
            elif event["type"] == "session_end":
                return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--url", help="a running server's URL (default: start one)")
    args = ap.parse_args()
    if args.url:
        counts = supervise(args.url)
    else:
        with local_server() as url:
            counts = supervise(url)
    print(
        f"{counts['proposals']} proposals answered: {counts['do_it']} do it, {counts['skip']} not "
        f"now; {counts['late']} too late; {counts['errors']} errors"
    )


if __name__ == "__main__":
    main()
