"""Benchmark of the dispatch server over real HTTP: uvicorn in one process, robots in another.

For each database (SQLite file, PostgreSQL) and each fleet size (10, 100, 500 robots), a fresh
database and server; a separate load process runs one asyncio task per simulated robot speaking
the robot protocol only (no physics): a state heartbeat every second, `request_trip` while idle
(at the retry delay the server gives), and a `beacon` every few seconds along its leg's route,
`docked` at the end. Deliveries are submitted to keep the fleet busy. It reports requests per
second and p50/p99 latency per call, the submit-to-assigned latency, and, in a saturation run,
the throughput of `state` beside a bare FastAPI endpoint served by the same process.

    .venv/bin/python bench/bench_server.py            # full run (several minutes)
    .venv/bin/python bench/bench_server.py --quick    # shorter runs, fewer levels
"""

import argparse
import asyncio
import contextlib
import json
import os
import random
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

PG_ADMIN = os.environ.get("HERMES_BENCH_PG", "postgresql://postgres@127.0.0.1:5432/postgres")
MAP_NAME = "carleton"
STATE = {
    "layer": "wall_following",
    "battery": 0.9,
    "docked": False,
    "last_beacon": None,
    "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5},
}


# --- the server process -------------------------------------------------------------------


def serve(url: str, port: int) -> None:
    """Runs the real app (plus a bare endpoint for comparison) under uvicorn."""
    import faulthandler
    import signal

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # `kill -USR1 <pid>`: stacks
    import uvicorn

    from server.app import create_app
    from server.protocol import Ok, StateReport
    from server.settings import Settings

    settings = Settings(
        database_url=url,
        load_dwell_s=2.0,
        receipt_dwell_s=2.0,
        heartbeat_timeout_s=30.0,
        db_pool_size=20,
    )
    app = create_app(settings)

    @app.post("/bench/bare/{robot_id}", response_model=Ok)
    def bare(robot_id: int, report: StateReport) -> Ok:
        """The same body parsed and validated, no auth and no database."""
        return Ok()

    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning", access_log=False)


# --- setting up a database ----------------------------------------------------------------


@contextlib.contextmanager
def database(backend: str):
    """A fresh database URL for one run, removed afterwards."""
    if backend == "sqlite":
        with tempfile.TemporaryDirectory() as tmp:
            yield f"sqlite:///{tmp}/bench.db"
        return
    import psycopg

    name = f"hermes_bench_{uuid.uuid4().hex[:8]}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    try:
        yield (
            PG_ADMIN.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg://")
            + "/"
            + name
        )
    finally:
        with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def populate(url: str, robots: int) -> dict:
    """Migrates, imports the campus map, creates an API key and the robots (at docks)."""
    from datetime import UTC, datetime

    from server.db import make_engine, make_session_factory
    from server.migrate import upgrade
    from server.services import maps, staff
    from server.services import robots as robot_service
    from sim.tunnel_map import shipped_map_path

    upgrade(url)
    engine = make_engine(url, pool_size=1)
    now = datetime.now(UTC)
    data = json.loads(shipped_map_path(MAP_NAME).read_text())
    with make_session_factory(engine)() as session:
        row = maps.import_map(session=session, data=data, now=now)
        docks = sorted(b for b in maps.buildings(session, row.id).items())
        _key, key = staff.create_api_key(session=session, name="bench", admin=True, now=now)
        fleet = []
        for i in range(robots):
            home = docks[i % len(docks)][1]
            robot, token = robot_service.create_robot(
                session=session, name=f"bench-{i}", home=home, now=now
            )
            fleet.append({"id": robot.id, "token": token, "home": home})
    engine.dispose()
    return {"key": key, "robots": fleet, "buildings": [b for b, _ in docks]}


# --- the load process ---------------------------------------------------------------------


class Connection:
    """A minimal keep-alive HTTP/1.1 client on one socket (httpx's pool is slower than the
    server at hundreds of concurrent connections, and would measure itself)."""

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None
        self.lock = asyncio.Lock()

    async def request(self, method: str, path: str, body: dict | None, headers: dict) -> tuple:
        """Sends one request; returns (status, parsed JSON body)."""
        async with self.lock:
            if self.writer is None:
                self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
            payload = b"" if body is None else json.dumps(body).encode()
            lines = [
                f"{method} {path} HTTP/1.1",
                f"Host: {self.host}",
                f"Content-Length: {len(payload)}",
                "Content-Type: application/json",
                *(f"{k}: {v}" for k, v in headers.items()),
            ]
            self.writer.write(("\r\n".join(lines) + "\r\n\r\n").encode() + payload)
            head = await self.reader.readuntil(b"\r\n\r\n")
            status = int(head.split(b" ", 2)[1])
            length = 0
            for line in head.split(b"\r\n")[1:]:
                name, _, value = line.partition(b":")
                if name.strip().lower() == b"content-length":
                    length = int(value)
            data = await self.reader.readexactly(length) if length else b""
            return status, (json.loads(data) if data else None)

    async def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            with contextlib.suppress(Exception):
                await self.writer.wait_closed()


class Recorder:
    """Latencies per call, counted only inside the measurement window."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, int] = defaultdict(int)
        self.measuring = False

    async def call(
        self, conn: Connection, kind: str, path: str, body: dict, headers: dict
    ) -> dict | None:
        """One timed POST; the answer's JSON, or None on an error."""
        start = time.perf_counter()
        try:
            status, data = await conn.request("POST", path, body, headers)
        except (OSError, asyncio.IncompleteReadError):
            self.errors[kind] += self.measuring
            return None
        elapsed = time.perf_counter() - start
        if self.measuring:
            self.samples[kind].append(elapsed)
            self.errors[kind] += status >= 400
        return data if status < 400 else None


async def robot_loop(
    conn: Connection,
    rec: Recorder,
    robot: dict,
    stop: asyncio.Event,
    rng: random.Random,
    beacon_interval_s: float,
) -> None:
    """One simulated robot: heartbeats, trip requests, beacons along the route, docking."""
    headers = {"Authorization": f"Bearer {robot['token']}"}
    base = f"/api/v1/robots/{robot['id']}"
    here, goal, next_node = robot["home"], None, None
    await asyncio.sleep(rng.random())
    next_beacon = next_request = time.monotonic()
    while not stop.is_set():
        now = time.monotonic()
        await rec.call(conn, "state", f"{base}/state", {**STATE, "last_beacon": here}, headers)
        if goal is None and now >= next_request:
            answer = await rec.call(conn, "request_trip", f"{base}/request_trip", {}, headers)
            if answer and answer["instruction"] == "start":
                goal, next_node = answer["leg"]["to"], here
            else:
                next_request = now + (answer or {}).get("retry_after_s", 2.0)
        elif goal is not None and now >= next_beacon:
            here = next_node
            answer = await rec.call(conn, "beacon", f"{base}/beacon", {"beacon": here}, headers)
            next_beacon = now + beacon_interval_s
            if answer and answer["instruction"] == "dock":
                docked = {"type": "docked", "node": here, "detail": ""}
                await rec.call(conn, "events", f"{base}/events", docked, headers)
                goal, next_request = None, now
            elif answer and answer["next"]:
                next_node = answer["next"]
            elif answer:
                goal = None  # the trip went away (cancelled, failed): ask again
        await asyncio.sleep(max(0.0, 1.0 - (time.monotonic() - now)))


async def feeder(
    conn: Connection,
    rec: Recorder,
    setup: dict,
    stop: asyncio.Event,
    rng: random.Random,
    per_s: float,
) -> None:
    """Submits deliveries between random buildings at a steady rate."""
    headers = {"Authorization": f"Bearer {setup['key']}"}
    while not stop.is_set():
        pickup, destination = rng.sample(setup["buildings"], 2)
        body = {
            "sender": "bench",
            "recipient": "bench",
            "pickup": pickup,
            "destination": destination,
            "priority": rng.choice(["normal", "urgent"]),
        }
        await rec.call(conn, "submit", "/api/v1/deliveries", body, headers)
        await asyncio.sleep(1.0 / per_s)


async def run_fleet(
    port: int, setup: dict, warmup_s: float, duration_s: float, beacon_interval_s: float, seed: int
) -> dict:
    """Drives the whole fleet; returns the latencies measured after the warm-up."""
    rec, stop, rng = Recorder(), asyncio.Event(), random.Random(seed)
    conns = [Connection("127.0.0.1", port) for _ in range(len(setup["robots"]) + 1)]
    tasks = [
        asyncio.create_task(
            robot_loop(conns[i], rec, r, stop, random.Random(seed + i), beacon_interval_s)
        )
        for i, r in enumerate(setup["robots"])
    ]
    per_s = max(0.5, len(setup["robots"]) / 100)  # 5 deliveries/s at 500 robots
    tasks.append(asyncio.create_task(feeder(conns[-1], rec, setup, stop, rng, per_s)))
    await asyncio.sleep(warmup_s)
    rec.measuring = True
    started = time.perf_counter()
    await asyncio.sleep(duration_s)
    rec.measuring = False
    elapsed = time.perf_counter() - started
    stop.set()
    await asyncio.gather(*tasks)
    assigned = await submit_to_assigned(conns[-1], setup["key"])
    for conn in conns:
        await conn.close()
    return {
        "elapsed_s": elapsed,
        "samples": rec.samples,
        "errors": rec.errors,
        "submit_to_assigned": assigned,
    }


async def submit_to_assigned(conn: Connection, key: str) -> list[float]:
    """Seconds from `queued` to `assigned` for every delivery that got a robot."""
    from datetime import datetime

    _status, deliveries = await conn.request(
        "GET", "/api/v1/deliveries", None, {"Authorization": f"Bearer {key}"}
    )
    waits = []
    for delivery in deliveries:
        steps = {s["status"]: s["at"] for s in reversed(delivery["steps"])}  # first of each
        if "queued" in steps and "assigned" in steps:
            gap = datetime.fromisoformat(steps["assigned"]) - datetime.fromisoformat(
                steps["queued"]
            )
            waits.append(gap.total_seconds())
    return waits


async def saturate(conn: Connection, robot: dict, kind: str, stop_at: float) -> int:
    """One closed-loop client: calls back to back until `stop_at`; returns the successes."""
    headers = {"Authorization": f"Bearer {robot['token']}"}
    path = f"/bench/bare/{robot['id']}" if kind == "bare" else f"/api/v1/robots/{robot['id']}/state"
    count = 0
    while time.perf_counter() < stop_at:
        status, _ = await conn.request("POST", path, STATE, headers)
        count += status == 200
    await conn.close()
    return count


async def run_saturation(port: int, setup: dict, duration_s: float, workers: int) -> dict:
    """Closed-loop maximum throughput of `state` and of the bare endpoint."""
    results = {}
    robots = setup["robots"]
    for kind in ("bare", "state"):
        started = time.perf_counter()
        counts = await asyncio.gather(
            *(
                saturate(
                    Connection("127.0.0.1", port),
                    robots[i % len(robots)],
                    kind,
                    started + duration_s,
                )
                for i in range(workers)
            )
        )
        results[kind] = sum(counts) / (time.perf_counter() - started)
    return results


def load_main(args: argparse.Namespace) -> None:
    """The load process: reads the setup, runs one phase, prints JSON."""
    setup = json.loads(Path(args.setup).read_text())
    try:
        from uvloop import run
    except ImportError:
        run = asyncio.run
    if args.phase == "fleet":
        out = run(
            run_fleet(args.port, setup, args.warmup, args.duration, args.beacon_interval, args.seed)
        )
    else:
        out = run(run_saturation(args.port, setup, args.duration, args.workers))
    print(json.dumps(out))


# --- the orchestrator ---------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def server_process(url: str):
    """The server under uvicorn in a subprocess, ready to answer."""
    import httpx

    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, __file__, "--role", "server", "--db", url, "--port", str(port)], cwd=REPO
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                httpx.get(f"http://127.0.0.1:{port}/openapi.json", timeout=2)
                break
            except httpx.TransportError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise RuntimeError("the server did not start") from None
                time.sleep(0.2)
        yield port
    finally:
        proc.terminate()
        proc.wait(30)


def load_process(port: int, setup_file: str, phase: str, args: argparse.Namespace) -> dict:
    """Runs one phase in a separate load-generating process."""
    cmd = [
        sys.executable,
        __file__,
        "--role",
        "load",
        "--port",
        str(port),
        "--setup",
        setup_file,
        "--phase",
        phase,
        "--seed",
        str(args.seed),
        "--workers",
        str(args.workers),
        "--beacon-interval",
        str(args.beacon_interval),
    ]
    if phase == "fleet":
        cmd += ["--duration", str(args.duration), "--warmup", str(args.warmup)]
    else:
        cmd += ["--duration", str(args.saturation_duration)]
    done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (0..100) by nearest rank."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * len(ordered)) - 1))]


def run_level(backend: str, robots: int, args: argparse.Namespace) -> tuple[dict, dict | None]:
    """One fleet size on one backend: fresh database, fresh server, fleet phase (+ saturation)."""
    with database(backend) as url, tempfile.NamedTemporaryFile("w", suffix=".json") as setup_file:
        json.dump(populate(url, robots), setup_file)
        setup_file.flush()
        with server_process(url) as port:
            fleet = load_process(port, setup_file.name, "fleet", args)
            saturation = (
                load_process(port, setup_file.name, "saturation", args)
                if robots == max(args.robots)
                else None
            )
    return fleet, saturation


def report(rows: list[tuple[str, int, dict]], saturations: dict[str, dict]) -> None:
    """Prints the table of figures."""
    print()
    print(
        f"{'backend':9} {'robots':>6} {'call':13} {'req/s':>8} {'p50 ms':>8} {'p99 ms':>8} "
        f"{'errors':>6}"
    )
    for backend, robots, fleet in rows:
        for kind in ("state", "beacon", "request_trip", "events", "submit"):
            samples = fleet["samples"].get(kind, [])
            if not samples:
                continue
            rate = len(samples) / fleet["elapsed_s"]
            print(
                f"{backend:9} {robots:6d} {kind:13} {rate:8.1f} "
                f"{percentile(samples, 50) * 1000:8.2f} {percentile(samples, 99) * 1000:8.2f} "
                f"{fleet['errors'].get(kind, 0):6d}"
            )
        waits = fleet["submit_to_assigned"]
        if waits:
            print(
                f"{backend:9} {robots:6d} {'submit->assigned':16} n={len(waits)} "
                f"mean {statistics.mean(waits) * 1000:.0f} ms, "
                f"p50 {percentile(waits, 50) * 1000:.0f} ms, "
                f"p99 {percentile(waits, 99) * 1000:.0f} ms"
            )
    print()
    for backend, sat in saturations.items():
        print(
            f"{backend:9} saturation: bare endpoint {sat['bare']:.0f} req/s, "
            f"state {sat['state']:.0f} req/s = {sat['state'] / sat['bare'] * 100:.0f}% of bare"
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="short runs: 10 and 100 robots, 8 s each"
    )
    parser.add_argument(
        "--robots",
        type=lambda s: [int(x) for x in s.split(",")],
        default=[10, 100, 500],
        help="fleet sizes (default 10,100,500)",
    )
    parser.add_argument("--backends", default="sqlite,postgres", help="sqlite,postgres")
    parser.add_argument("--duration", type=float, default=20.0, help="measured seconds per level")
    parser.add_argument("--warmup", type=float, default=4.0, help="seconds before measuring")
    parser.add_argument(
        "--beacon-interval",
        type=float,
        default=3.0,
        help="seconds between beacons of a robot on a leg (default 3)",
    )
    parser.add_argument("--saturation-duration", type=float, default=8.0)
    parser.add_argument("--workers", type=int, default=32, help="clients in the saturation run")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument(
        "--role", choices=["main", "server", "load"], default="main", help=argparse.SUPPRESS
    )
    parser.add_argument("--db", help=argparse.SUPPRESS)
    parser.add_argument("--port", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--setup", help=argparse.SUPPRESS)
    parser.add_argument("--phase", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == "server":
        return serve(args.db, args.port)
    if args.role == "load":
        return load_main(args)
    if args.quick:
        args.robots, args.duration, args.warmup, args.saturation_duration = [10, 100], 8.0, 3.0, 4.0
    rows, saturations = [], {}
    for backend in args.backends.split(","):
        for robots in args.robots:
            print(f"running {backend} with {robots} robots ...", flush=True)
            fleet, saturation = run_level(backend, robots, args)
            rows.append((backend, robots, fleet))
            if saturation is not None:
                saturations[backend] = saturation
    report(rows, saturations)


if __name__ == "__main__":
    main()
