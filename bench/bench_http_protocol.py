"""Benchmark: what a robot's request costs in uvicorn's HTTP protocol alone, with the head bounded
(`server/runtime/http_protocol.py`, httptools or h11) and without (uvicorn's own httptools).

In one process, with no sockets and no machine's noise beyond the CPU's: a robot's state report,
as httpx sends it, is fed to each protocol on one kept-alive connection and answered by an ASGI
app that does nothing; the CPU time per request is measured in batches, the variants taking
turns, and the median of the batches printed with its ratio to uvicorn's own protocol.

    .venv/bin/python bench/bench_http_protocol.py [--requests 3000] [--rounds 9]
"""

from __future__ import annotations

import argparse
import asyncio
import functools
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from uvicorn.config import Config  # noqa: E402
from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol  # noqa: E402
from uvicorn.server import ServerState  # noqa: E402

from server.runtime.http_protocol import BoundedH11Protocol, BoundedHttpToolsProtocol  # noqa: E402
from server.runtime.limits import Limits  # noqa: E402

BODY = b'{"layer":"intersection","battery":0.8,"docked":false,"last_beacon":"I1"}'
REQUEST = (
    b"POST /api/v1/robots/17/state HTTP/1.1\r\nHost: 127.0.0.1:8000\r\nAccept: */*\r\n"
    b"Accept-Encoding: gzip, deflate\r\nConnection: keep-alive\r\n"
    b"User-Agent: python-httpx/0.28.1\r\n"
    b"Authorization: Bearer hr_HACeQF56gSDCf4wz5NImUtSG4ANiGLI2teHOkvF5zxQ\r\n"
    b"Content-Type: application/json\r\nContent-Length: " + str(len(BODY)).encode() + b"\r\n\r\n"
) + BODY
ANSWER = b'{"ok":true}'
VARIANTS = {
    "uvicorn httptools": HttpToolsProtocol,
    "bounded httptools": functools.partial(BoundedHttpToolsProtocol, limits=Limits()),
    "bounded h11": functools.partial(BoundedH11Protocol, limits=Limits()),
}


async def app(scope, receive, send) -> None:
    """Reads the body and answers `{"ok":true}`."""
    while (await receive()).get("more_body"):
        pass
    headers = [(b"content-type", b"application/json"), (b"content-length", b"11")]
    await send({"type": "http.response.start", "status": 200, "headers": headers})
    await send({"type": "http.response.body", "body": ANSWER})


class Sink(asyncio.Transport):
    """A transport that counts the answers written to it."""

    def __init__(self) -> None:
        super().__init__()
        self.answers, self.closing = 0, False

    def write(self, data: bytes) -> None:
        self.answers += data.endswith(ANSWER)

    def get_extra_info(self, name, default=None):
        return {"peername": ("127.0.0.1", 50000), "sockname": ("127.0.0.1", 8000)}.get(name)

    def is_closing(self) -> bool:
        return self.closing

    def close(self) -> None:
        self.closing = True

    def pause_reading(self) -> None:
        pass

    def resume_reading(self) -> None:
        pass


async def batch(protocol_class, requests: int) -> float:
    """CPU microseconds per request over one connection answering `requests` reports."""
    config = Config(app=app, lifespan="off", log_level="warning", access_log=False)
    config.load()
    protocol = protocol_class(config=config, server_state=ServerState(), app_state={})
    sink = Sink()
    protocol.connection_made(sink)
    started = time.process_time()
    for i in range(requests):
        protocol.data_received(REQUEST)
        while sink.answers <= i:
            await asyncio.sleep(0)
    spent = time.process_time() - started
    protocol.connection_lost(None)
    return spent / requests * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=3000, help="requests per batch")
    parser.add_argument("--rounds", type=int, default=9, help="batches of each variant")
    args = parser.parse_args()
    times: dict[str, list[float]] = {name: [] for name in VARIANTS}
    for round_ in range(args.rounds):
        order = list(VARIANTS) if round_ % 2 == 0 else list(reversed(VARIANTS))
        for name in order:
            times[name].append(asyncio.run(batch(VARIANTS[name], args.requests)))
    base = statistics.median(times["uvicorn httptools"])
    print(f"CPU per request (median of {args.rounds} batches of {args.requests}), "
          f"{len(REQUEST)}-byte state report")  # fmt: skip
    for name, values in times.items():
        median = statistics.median(values)
        print(f"{name:<20}{median:8.1f} us  (min {min(values):.1f}, max {max(values):.1f})"
              f"  x{median / base:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
