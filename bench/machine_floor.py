"""The machine's floor for one HTTP round trip: the least latency any server can show here.

A raw ASGI app that answers `{}` (no FastAPI, no validation, no database, no other request)
runs under uvicorn in its own process, and the benchmark's own client (the load process's
keep-alive connection, `server_http.Connection`) calls it about 10 times a second, at random
moments, like the bare probe beside the fleet. Whatever this shows at p99 (the hypervisor's
pauses, the kernel's scheduling, uvicorn and the client themselves) is in every latency the
server benchmark reports, and no server code can take it away.

    .venv/bin/python bench/machine_floor.py --seconds 40 --windows 3
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import random
import socket
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from server_http import Connection  # noqa: E402
from server_report import window_summary  # noqa: E402


async def app(scope: dict, receive, send) -> None:
    """Answers every HTTP request with `{}` and nothing else."""
    if scope["type"] != "http":
        return
    while (await receive()).get("more_body"):
        pass
    headers = [(b"content-type", b"application/json"), (b"content-length", b"2")]
    await send({"type": "http.response.start", "status": 200, "headers": headers})
    await send({"type": "http.response.body", "body": b"{}"})


@contextlib.contextmanager
def _floor_server():
    """The raw app under uvicorn in a subprocess, ready: yields its port."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    cmd = [sys.executable, __file__, "--serve", str(port)]
    proc = subprocess.Popen(cmd, cwd=HERE)
    try:
        deadline = time.monotonic() + 30
        while True:
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 1):
                break
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError("the floor server did not start")
            time.sleep(0.1)
        yield port
    finally:
        proc.terminate()
        proc.wait(30)


async def _probe(port: int, seconds: float, rng: random.Random) -> list[float]:
    connection, latencies = Connection("127.0.0.1", port), []
    await connection.request("POST", "/", {}, {})  # opens the connection, unmeasured
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        started = time.perf_counter()
        await connection.request("POST", "/", {}, {})
        latencies.append(time.perf_counter() - started)
        await asyncio.sleep(0.05 + 0.1 * rng.random())
    return latencies


def measure(seconds: float, seed: int) -> list[float]:
    """One window: the round trips' latencies, in seconds."""
    with _floor_server() as port:
        return asyncio.run(_probe(port, seconds, random.Random(seed)))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seconds", type=float, default=40.0, help="length of a window (default 40)"
    )
    parser.add_argument("--windows", type=int, default=1, help="windows, each reported (default 1)")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--serve", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve is not None:
        import uvicorn

        uvicorn.run(app, host="127.0.0.1", port=args.serve, log_level="warning", access_log=False)
        return
    for window in range(args.windows):
        print(f"window {window + 1} of {args.windows} ({args.seconds:g} s) ...", flush=True)
        latencies = measure(args.seconds, args.seed + window)
        print(f"machine floor: {window_summary(latencies)}", flush=True)


if __name__ == "__main__":
    main()
