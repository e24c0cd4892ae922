"""The load process's instruments: a minimal keep-alive HTTP/1.1 client, a recorder of
latencies (as the client sees them, and as the app reports them), the load process's own event
loop lag, and CPU meters for the server, the load process and the whole machine."""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import threading
import time
from collections import defaultdict


class Connection:
    """One keep-alive HTTP/1.1 connection (a robot's own; httpx's pool costs more CPU than the
    server at hundreds of connections, and the benchmark would measure itself)."""

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None
        self.lock = asyncio.Lock()

    async def request(self, method: str, path: str, body: dict | None, headers: dict) -> tuple:
        """Sends one request; returns (status, parsed JSON body, app milliseconds or None)."""
        async with self.lock:
            if self.writer is None:
                self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
            self.writer.write(self._encode(method, path, body, headers))
            head = await self.reader.readuntil(b"\r\n\r\n")
            status = int(head.split(b" ", 2)[1])
            fields = dict(_field(line) for line in head.split(b"\r\n")[1:] if b":" in line)
            length = int(fields.get(b"content-length", 0))
            data = await self.reader.readexactly(length) if length else b""
            app_ms = fields.get(b"x-app-ms")
            return status, (json.loads(data) if data else None), app_ms and float(app_ms)

    def _encode(self, method: str, path: str, body: dict | None, headers: dict) -> bytes:
        payload = b"" if body is None else json.dumps(body).encode()
        lines = [
            f"{method} {path} HTTP/1.1",
            f"Host: {self.host}",
            f"Content-Length: {len(payload)}",
            "Content-Type: application/json",
            *(f"{k}: {v}" for k, v in headers.items()),
        ]
        return ("\r\n".join(lines) + "\r\n\r\n").encode() + payload

    async def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            with contextlib.suppress(Exception):
                await self.writer.wait_closed()


def _field(line: bytes) -> tuple[bytes, bytes]:
    name, _, value = line.partition(b":")
    return name.strip().lower(), value.strip()


class Recorder:
    """Latencies per call (client-side, and the app's own), counted only while measuring."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = defaultdict(list)
        self.app: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, int] = defaultdict(int)
        self.measuring = False

    async def call(
        self, conn: Connection, kind: str, path: str, body: dict, headers: dict
    ) -> dict | None:
        """One timed POST; the answer's JSON, or None on an error."""
        start = time.perf_counter()
        try:
            status, data, app_ms = await conn.request("POST", path, body, headers)
        except (OSError, asyncio.IncompleteReadError):
            self.errors[kind] += self.measuring
            return None
        elapsed = time.perf_counter() - start
        if self.measuring:
            self.samples[kind].append(elapsed)
            if app_ms is not None:
                self.app[kind].append(app_ms / 1000)
            self.errors[kind] += status >= 400
        return data if status < 400 else None


async def loop_lag(stop: asyncio.Event, rec: Recorder, period_s: float = 0.01) -> None:
    """How late the load process's own event loop wakes up: what it could add to a latency."""
    while not stop.is_set():
        start = time.perf_counter()
        await asyncio.sleep(period_s)
        if rec.measuring:
            rec.samples["(load loop lag)"].append(time.perf_counter() - start - period_s)


class CpuMeter:
    """CPU seconds used by the server process, this process and the machine, over a window."""

    def __init__(self, server_pid: int | None) -> None:
        self.server_pid = server_pid
        self.start = self._read()

    def _read(self) -> tuple[float, float, float, float]:
        server = _process_cpu(self.server_pid) if self.server_pid else 0.0
        return time.perf_counter(), server, time.process_time(), _machine_busy()

    def shares(self) -> dict[str, float]:
        """Cores' worth busy since the start: server, load process, the whole machine."""
        end = self._read()
        wall = end[0] - self.start[0]
        keys = ("server", "load", "machine")
        return {k: (b - a) / wall for k, a, b in zip(keys, self.start[1:], end[1:], strict=True)}


def _process_cpu(pid: int) -> float:
    """User + system CPU seconds of a process and its threads (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _machine_busy() -> float:
    """CPU seconds all cores spent busy since boot (everything but idle and iowait)."""
    with open("/proc/stat") as stat:
        values = [int(v) for v in stat.readline().split()[1:]]
    return (sum(values[:8]) - values[3] - values[4]) / os.sysconf("SC_CLK_TCK")


class StallProbe:
    """The machine's own stalls: how late a 10 ms sleep wakes up, on a thread of the otherwise
    idle benchmark process, from `start_after_s` (the load process's warm-up) until `stop`.
    Whatever the hypervisor or the kernel takes from every process shows here, with none of the
    server's or the load's work in it."""

    def __init__(self, start_after_s: float, period_s: float = 0.01) -> None:
        self.samples: list[float] = []
        self._start_at, self._period = time.perf_counter() + start_after_s, period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="stall-probe", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            start = time.perf_counter()
            time.sleep(self._period)
            if start >= self._start_at:
                self.samples.append(time.perf_counter() - start - self._period)

    def stop(self) -> list[float]:
        """Stops the probe; the lateness of each wake-up, in seconds."""
        self._stop.set()
        self._thread.join()
        return self.samples
