"""Benchmark: the robots' heartbeats while a flood of wrong passwords hits sign-in.

One real `hermes serve` (a fresh database, the campus map, R robots at docks, one staff user);
R robots in this process each send a state report every interval on their own keep-alive
connection; in rounds, a quiet phase (the robots alone) and a flood phase (N clients in another
process posting `POST /api/v1/session` with wrong passwords back to back, ignoring `Retry-After`)
take turns, so a slow spell of the machine falls on both alike. It prints the heartbeats' p50/p99
with and without the flood, their ratio, and how the sign-in attempts were answered.

    .venv/bin/python bench/bench_sign_in_flood.py                      # SQLite, one address
    .venv/bin/python bench/bench_sign_in_flood.py --addresses 1000     # a flood from many
    .venv/bin/python bench/bench_sign_in_flood.py --backend postgres
"""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import re
import secrets
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from server_app import database, populate  # noqa: E402

LISTENING = re.compile(r"Uvicorn running on (http://\S+:\d+)")
USER = "flood-target"
HEARTBEAT = {"layer": "intersection", "battery": 0.8, "docked": False}


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    add("--backend", choices=["sqlite", "postgres"], default="sqlite")
    add("--robots", type=int, default=20, help="robots heartbeating (default 20)")
    add("--interval", type=float, default=0.5, help="seconds between a robot's heartbeats")
    add("--flooders", type=int, default=24, help="concurrent sign-in clients (default 24)")
    add(
        "--addresses",
        type=int,
        default=1,
        help="addresses the flood comes from (X-Forwarded-For, which the server trusts from "
        "127.0.0.1): 1 meets the per-address limit at once, many reach the password check",
    )
    add("--call", choices=["sign-in", "malformed", "unauthenticated"], default="sign-in",
        help="what the flood posts: wrong passwords; or, as controls, the same sign-in call "
        "with a body FastAPI refuses (422, no password check, no limiter), or a call without "
        "credentials refused before the app (`GET /api/v1/map`, 401)")  # fmt: skip
    add("--phase", type=float, default=6.0, help="seconds per phase (default 6)")
    add("--rounds", type=int, default=3, help="quiet/flood rounds (default 3)")
    add("--seed", type=int, default=7)
    add("--role", choices=["main", "flood"], default="main", help=argparse.SUPPRESS)
    add("--url", help=argparse.SUPPRESS)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    if args.role == "flood":
        return print(json.dumps(asyncio.run(flood(args))), flush=True)
    with database(args.backend) as url:
        setup = populate(url, args.robots)
        _create_user(url)
        server = subprocess.Popen(
            [sys.executable, "-m", "hermes_cli", "serve", "--port", "0", "--db", url],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        try:
            base = _listening(server)
            report(args, rounds(args, base, setup["robots"]))
        finally:
            server.terminate()
            server.wait(30)


def _create_user(url: str) -> None:
    from datetime import UTC, datetime

    from server.db import make_engine, make_session_factory
    from server.services import staff

    engine = make_engine(url, pool_size=1)
    with make_session_factory(engine)() as session:
        staff.create_user(session=session, name=USER, password=secrets.token_urlsafe(16),
                          admin=False, now=datetime.now(UTC))  # fmt: skip
    engine.dispose()


def _listening(server: subprocess.Popen) -> str:
    """The server's base URL once it listens (its output is then drained in a thread)."""
    import threading

    for line in server.stdout:
        if found := LISTENING.search(line):
            threading.Thread(target=server.stdout.read, daemon=True).start()  # drained
            return found.group(1)
    raise RuntimeError("hermes serve did not start")


def rounds(args: argparse.Namespace, base: str, robots: list[dict]) -> dict:
    """Quiet and flood phases in turn: each phase's heartbeat latencies and the flood's counts."""
    samples = {"quiet": [], "flood": []}
    failed, answers = Counter(), Counter()
    for round_ in range(args.rounds):
        for kind in ("quiet", "flood"):
            print(f"round {round_ + 1} of {args.rounds}: {kind} ...", flush=True)
            flooder = _start_flood(args, base) if kind == "flood" else None
            latencies, errors = asyncio.run(heartbeats(args, base, robots, round_))
            samples[kind] += latencies
            failed[kind] += errors
            if flooder is not None:
                out, _ = flooder.communicate(timeout=60)
                answers.update(json.loads(out.strip().splitlines()[-1]))
    return {"samples": samples, "failed": failed, "answers": answers}


def _start_flood(args: argparse.Namespace, base: str) -> subprocess.Popen:
    """The flood in its own process, for a phase (it says when it starts)."""
    cmd = [sys.executable, __file__, "--role", "flood", "--url", base,
           "--flooders", str(args.flooders), "--addresses", str(args.addresses),
           "--phase", str(args.phase + 1.0), "--seed", str(args.seed),
           "--call", args.call]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "flooding"
    return proc


async def heartbeats(args, base: str, robots: list[dict], round_: int) -> tuple[list, int]:
    """Every robot reports its state each interval for one phase: latencies (ms), failures."""
    import httpx

    rng = random.Random(args.seed + round_)
    stop_at = time.perf_counter() + args.phase
    latencies, failures = [], 0

    async def robot(entry: dict) -> None:
        nonlocal failures
        auth = {"Authorization": f"Bearer {entry['token']}"}
        async with httpx.AsyncClient(base_url=base, headers=auth, timeout=30) as client:
            await asyncio.sleep(rng.uniform(0, args.interval))
            while (started := time.perf_counter()) < stop_at:
                answer = await client.post(f"/api/v1/robots/{entry['id']}/state", json=HEARTBEAT)
                latencies.append((time.perf_counter() - started) * 1000)
                failures += answer.status_code != 200
                await asyncio.sleep(max(0.0, started + args.interval - time.perf_counter()))

    await asyncio.gather(*(robot(entry) for entry in robots))
    return latencies, failures


async def flood(args: argparse.Namespace) -> dict:
    """N clients post wrong passwords back to back: the answers' statuses counted."""
    import httpx

    rng, answers = random.Random(args.seed), Counter()
    stop_at = time.perf_counter() + args.phase

    async def flooder() -> None:
        async with httpx.AsyncClient(base_url=args.url, timeout=30) as client:
            while time.perf_counter() < stop_at:
                name = USER if rng.random() < 0.5 else f"guess-{rng.randrange(10**6)}"
                i = rng.randrange(args.addresses)
                forwarded = f"10.{i >> 16 & 255}.{i >> 8 & 255}.{i & 255}"
                headers = {"X-Forwarded-For": forwarded} if args.addresses > 1 else {}
                body = {"name": name, "password": secrets.token_urlsafe(12)}
                if args.call == "malformed":
                    body = {"name": name}  # no password: 422 from the route's validation
                if args.call == "unauthenticated":
                    answer = await client.get("/api/v1/map", headers=headers)
                else:
                    answer = await client.post("/api/v1/session", json=body, headers=headers)
                answers[str(answer.status_code)] += 1

    print("flooding", flush=True)
    await asyncio.gather(*(flooder() for _ in range(args.flooders)))
    return dict(answers)


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


def report(args: argparse.Namespace, figures: dict) -> None:
    samples, failed, answers = figures["samples"], figures["failed"], figures["answers"]
    print(
        f"\n{args.backend}, {args.robots} robots every {args.interval:g} s, {args.flooders} "
        f"flooders ({args.call}) from {args.addresses} address(es), "
        f"{args.rounds} x {args.phase:g} s each"
    )
    print(f"{'heartbeats':<12}{'n':>7}{'failed':>8}{'p50 ms':>9}{'p99 ms':>9}")
    for kind in ("quiet", "flood"):
        values = samples[kind]
        print(f"{kind:<12}{len(values):>7}{failed[kind]:>8}"
              f"{percentile(values, 0.5):>9.1f}{percentile(values, 0.99):>9.1f}")  # fmt: skip
    for q, label in ((0.5, "p50"), (0.99, "p99")):
        ratio = percentile(samples["flood"], q) / percentile(samples["quiet"], q)
        print(f"flood / quiet {label}: {ratio:.2f}")
    total = sum(answers.values())
    seconds = args.rounds * (args.phase + 1.0)
    shares = ", ".join(f"{status}: {count}" for status, count in sorted(answers.items()))
    print(f"flood calls answered: {total} ({total / seconds:.0f}/s) - {shares}")


if __name__ == "__main__":
    main()
