"""Benchmark of the dispatch server over real HTTP: uvicorn in one process, robots in another.

For each database (SQLite file, PostgreSQL) and each fleet size (10, 100, 500 robots), a fresh
database and server; a separate load process runs one asyncio task and one keep-alive connection
per simulated robot speaking the robot protocol only (bench/server_load.py). It reports requests
per second and p50/p99 latency per call, both as the robot sees it and as the app measured it
(so the load process's own delays show), the CPU used by the server, by the load process and by
the whole 2-core machine, the submit-to-assigned latency, and, in a saturation run at the
largest fleet, the throughput of `state` beside a bare FastAPI endpoint served by the same
process. Each round starts with the machine floor (bench/machine_floor.py: a raw ASGI app that
does nothing), and the targets are read against it (issue 12): at 500 robots, beacon p99 as the
robot sees it <= floor p99 + 10 ms and <= 10 ms in the app; state throughput >= 100% of the
bare endpoint; submit to assigned p99 <= floor p99 + 30 ms.

    .venv/bin/python bench/bench_server.py            # full run (several minutes)
    .venv/bin/python bench/bench_server.py --quick    # shorter runs, fewer levels
    .venv/bin/python bench/bench_server.py --save a.json ...; ... --pool a.json b.json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import machine_floor  # noqa: E402
from server_app import database, populate, serve  # noqa: E402
from server_http import StallProbe  # noqa: E402
from server_load import load_main  # noqa: E402
from server_report import report  # noqa: E402


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def server_process(url: str, http: str):
    """The server under uvicorn in a subprocess, ready to answer: yields (port, pid)."""
    import httpx

    port = free_port()
    cmd = [sys.executable, __file__, "--role", "server", "--db", url, "--port", str(port)]
    cmd += ["--http", http]
    proc = subprocess.Popen(cmd, cwd=REPO)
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
        yield port, proc.pid
    finally:
        proc.terminate()
        proc.wait(30)


def load_process(port: int, pid: int, setup_file: str, phase: str, args) -> dict:
    """Runs one phase in a separate load-generating process."""
    duration = args.duration if phase == "fleet" else args.saturation_duration
    options = {
        "--role": "load",
        "--port": port,
        "--server-pid": pid,
        "--setup": setup_file,
        "--phase": phase,
        "--seed": args.seed,
        "--workers": args.workers,
        "--beacon-interval": args.beacon_interval,
        "--duration": duration,
        "--warmup": args.warmup,
    }
    cmd = [sys.executable, __file__, *(str(x) for pair in options.items() for x in pair)]
    done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_level(backend: str, robots: int, args, saturate: bool) -> tuple[dict, dict | None]:
    """One fleet size on one backend: fresh database, fresh server, fleet phase (+ saturation)."""
    with database(backend) as url, tempfile.NamedTemporaryFile("w", suffix=".json") as setup_file:
        json.dump(populate(url, robots), setup_file)
        setup_file.flush()
        with server_process(url, args.http) as (port, pid):
            probe = StallProbe(start_after_s=args.warmup)
            fleet = load_process(port, pid, setup_file.name, "fleet", args)
            fleet["samples"]["(machine stall)"] = probe.stop()
            saturation = None
            if saturate:
                saturation = load_process(port, pid, setup_file.name, "saturation", args)
    return fleet, saturation


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add = parser.add_argument
    add("--quick", action="store_true", help="short runs: 10 and 100 robots, 8 s each")
    add("--robots", type=lambda s: [int(x) for x in s.split(",")], default=[10, 100, 500],
        help="fleet sizes (default 10,100,500)")  # fmt: skip
    add("--backends", default="sqlite,postgres", help="sqlite,postgres (default both)")
    add(
        "--duration",
        type=float,
        default=40.0,
        help="measured seconds per level (default 40: some 700 beacons at 500 robots, enough "
        "for a p99 that is not one unlucky sample)",
    )
    add("--warmup", type=float, default=4.0, help="seconds before measuring (default 4)")
    add("--beacon-interval", type=float, default=3.0,
        help="seconds between beacons of a robot on a leg (default 3)")  # fmt: skip
    add("--saturation-duration", type=float, default=8.0, help="seconds per saturation run")
    add("--workers", type=int, default=32, help="clients in the saturation run (default 32)")
    add("--repeat", type=int, default=1,
        help="runs of each level, pooled for the percentiles (default 1); each run's own "
        "beacon p99 is printed beside the pooled one")  # fmt: skip
    add("--floor-duration", type=float, default=30.0,
        help="seconds of the machine floor (bench/machine_floor.py: a raw ASGI app that does "
        "nothing, under uvicorn) measured before each round of levels (default 30; 0 skips)",
    )  # fmt: skip
    add("--save", help="also write the run's figures to this JSON file (for --pool)")
    add("--pool", nargs="+", metavar="FILE",
        help="print the report of saved runs pooled (from --save), measuring nothing")  # fmt: skip
    add("--seed", type=int, default=7)
    add("--http", choices=["httptools", "h11", "uvicorn"], default="httptools",
        help="the HTTP protocol: httptools or h11 with the head bounded (as `hermes serve` "
        "runs them; default httptools), or uvicorn's own, unbounded, to compare")  # fmt: skip
    for hidden in ("--db", "--setup", "--phase"):
        add(hidden, help=argparse.SUPPRESS)
    for hidden in ("--port", "--server-pid"):
        add(hidden, type=int, help=argparse.SUPPRESS)
    add("--role", choices=["main", "server", "load"], default="main", help=argparse.SUPPRESS)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    if args.role == "server":
        return serve(args.db, args.port, args.http)
    if args.role == "load":
        return load_main(args)
    if args.pool:
        return report(*pool_saved(args.pool))
    if args.quick:
        args.robots, args.duration, args.warmup, args.saturation_duration = [10, 100], 8.0, 3.0, 4.0
    # stopped by a signal, the run still stops its server and drops its database
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("bench_server: stopped"))
    runs, saturations, floors = defaultdict(list), {}, []
    # repeated runs go round the backends in turn, so that a slow spell of the machine falls
    # on both alike; the saturation runs once per backend, in the first round
    for round_ in range(args.repeat):
        if args.floor_duration > 0:
            print(f"measuring the machine floor ({args.floor_duration:g} s) ...", flush=True)
            floors.append(machine_floor.measure(args.floor_duration, args.seed + round_))
        for backend in args.backends.split(","):
            for robots in args.robots:
                label = f" (run {round_ + 1} of {args.repeat})" if args.repeat > 1 else ""
                print(f"running {backend} with {robots} robots{label} ...", flush=True)
                saturate = round_ == 0 and robots == max(args.robots)
                fleet, saturation = run_level(backend, robots, args, saturate)
                runs[backend, robots].append(fleet)
                if saturation is not None:
                    saturations[backend] = saturation
    levels = [(backend, robots, fleets) for (backend, robots), fleets in runs.items()]
    if args.save:
        saved = {"levels": levels, "saturations": saturations, "floors": floors}
        Path(args.save).write_text(json.dumps(saved))
    report(levels, saturations, floors)


def pool_saved(paths: list[str]) -> tuple[list, dict, list]:
    """The runs of several saved files as one: each level's fleets together, the floors of
    every round, each backend's saturation averaged over the files."""
    levels, saturations, floors = defaultdict(list), defaultdict(list), []
    for path in paths:
        saved = json.loads(Path(path).read_text())
        for backend, robots, fleets in saved["levels"]:
            levels[backend, robots] += fleets
        for backend, sat in saved["saturations"].items():
            saturations[backend].append(sat)
        floors += saved["floors"]
    mean = {b: {k: sum(s[k] for s in sats) / len(sats) for k in ("bare", "state")}
            | {"bare_cpu": sats[0]["bare_cpu"], "state_cpu": sats[0]["state_cpu"]}
            for b, sats in saturations.items()}  # fmt: skip
    return [(b, r, f) for (b, r), f in levels.items()], mean, floors


if __name__ == "__main__":
    main()
