"""The load process of bench_server.py: one asyncio task and one keep-alive connection per
simulated robot, speaking the robot protocol only (no physics), and a closed-loop saturation run.

A robot sends a state heartbeat every second, `request_trip` while idle (at the retry delay the
server gives), a `beacon` every few seconds along its leg's route and `docked` at its end; a
feeder submits deliveries to keep the fleet busy."""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import sys
import time
from datetime import datetime
from pathlib import Path

from server_http import Connection, CpuMeter, Recorder, loop_lag

STATE = {
    "layer": "wall_following",
    "battery": 0.9,
    "docked": False,
    "last_beacon": None,
    "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5},
}


class Robot:
    """One simulated robot's protocol state: where it is, where it goes, when it speaks next."""

    def __init__(self, conn: Connection, rec: Recorder, robot: dict, beacon_s: float) -> None:
        self.conn, self.rec, self.beacon_s = conn, rec, beacon_s
        self.headers = {"Authorization": f"Bearer {robot['token']}"}
        self.base = f"/api/v1/robots/{robot['id']}"
        self.here, self.goal, self.next_node = robot["home"], None, None
        self.next_beacon = self.next_request = time.monotonic()

    async def call(self, kind: str, body: dict) -> dict | None:
        return await self.rec.call(self.conn, kind, f"{self.base}/{kind}", body, self.headers)

    async def second(self, now: float) -> None:
        """One second of the robot: a heartbeat, then a trip request or a beacon if one is due."""
        await self.call("state", {**STATE, "last_beacon": self.here})
        if self.goal is None and now >= self.next_request:
            answer = await self.call("request_trip", {})
            if answer and answer["instruction"] == "start":
                self.goal, self.next_node = answer["leg"]["to"], self.here
            else:
                self.next_request = now + (answer or {}).get("retry_after_s", 2.0)
        elif self.goal is not None and now >= self.next_beacon:
            await self.beacon(now)

    async def beacon(self, now: float) -> None:
        """The next beacon on the route; docks when told to, asks again if the trip went away."""
        self.here = self.next_node
        answer = await self.call("beacon", {"beacon": self.here})
        self.next_beacon = now + self.beacon_s
        if answer and answer["instruction"] == "dock":
            await self.call("events", {"type": "docked", "node": self.here, "detail": ""})
            self.goal, self.next_request = None, now
        elif answer and answer["next"]:
            self.next_node = answer["next"]
        elif answer:
            self.goal = None  # the trip went away (cancelled, failed): ask again


async def robot_loop(robot: Robot, stop: asyncio.Event, rng: random.Random) -> None:
    """Drives one robot once a second until `stop`."""
    await asyncio.sleep(rng.random())
    while not stop.is_set():
        now = time.monotonic()
        await robot.second(now)
        await asyncio.sleep(max(0.0, 1.0 - (time.monotonic() - now)))


async def feeder(conn: Connection, rec: Recorder, setup: dict, stop: asyncio.Event, rng, per_s):
    """Submits deliveries between random buildings at a steady rate."""
    headers = {"Authorization": f"Bearer {setup['key']}"}
    while not stop.is_set():
        pickup, destination = rng.sample(setup["buildings"], 2)
        priority = rng.choice(["normal", "urgent"])
        body = {"sender": "bench", "recipient": "bench", "pickup": pickup}
        body |= {"destination": destination, "priority": priority}
        await rec.call(conn, "submit", "/api/v1/deliveries", body, headers)
        await asyncio.sleep(1.0 / per_s)


async def bare_probe(conn: Connection, rec: Recorder, stop: asyncio.Event, rng) -> None:
    """The bare endpoint (no auth, no database) called 10 times a second beside the fleet: what
    the machine and the HTTP stack add by themselves in this run, to read the others against."""
    while not stop.is_set():
        await rec.call(conn, "(bare)", "/bench/bare/0", STATE, {})
        await asyncio.sleep(0.05 + 0.1 * rng.random())


async def run_fleet(port: int, setup: dict, args: argparse.Namespace) -> dict:
    """Drives the whole fleet; returns the latencies and CPU shares measured after the warm-up."""
    rec, stop = Recorder(), asyncio.Event()
    conns = [Connection("127.0.0.1", port) for _ in range(len(setup["robots"]) + 2)]
    robots = [
        Robot(c, rec, r, args.beacon_interval) for c, r in zip(conns, setup["robots"], strict=False)
    ]
    tasks = [
        asyncio.create_task(robot_loop(robot, stop, random.Random(args.seed + i)))
        for i, robot in enumerate(robots)
    ]
    per_s = max(0.5, len(robots) / 100)  # 5 deliveries/s at 500 robots
    feed = feeder(conns[-1], rec, setup, stop, random.Random(args.seed), per_s)
    probe = bare_probe(conns[-2], rec, stop, random.Random(args.seed + 1))
    tasks += [asyncio.create_task(feed), asyncio.create_task(loop_lag(stop, rec))]
    tasks.append(asyncio.create_task(probe))
    await asyncio.sleep(args.warmup)
    rec.measuring, cpu, started = True, CpuMeter(args.server_pid), time.perf_counter()
    await asyncio.sleep(args.duration)
    rec.measuring, elapsed, shares = False, time.perf_counter() - started, cpu.shares()
    stop.set()
    await asyncio.gather(*tasks)
    assigned = await submit_to_assigned(conns[-1], setup["key"])
    for conn in conns:
        await conn.close()
    return {"elapsed_s": elapsed, "samples": rec.samples, "app": rec.app, "errors": rec.errors} | {
        "submit_to_assigned": assigned,
        "cpu": shares,
    }


async def submit_to_assigned(conn: Connection, key: str) -> list[float]:
    """Seconds from `queued` to `assigned` for every delivery that got a robot."""
    headers = {"Authorization": f"Bearer {key}"}
    _status, deliveries, _ms = await conn.request("GET", "/api/v1/deliveries", None, headers)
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
        status, _, _ = await conn.request("POST", path, STATE, headers)
        count += status == 200
    await conn.close()
    return count


async def run_saturation(port: int, setup: dict, args: argparse.Namespace) -> dict:
    """Closed-loop maximum throughput of `state` and of the bare endpoint, with CPU shares."""
    results, robots = {}, setup["robots"]
    for kind in ("bare", "state"):
        cpu, started = CpuMeter(args.server_pid), time.perf_counter()
        stop_at = started + args.duration
        clients = [
            saturate(Connection("127.0.0.1", port), robots[i % len(robots)], kind, stop_at)
            for i in range(args.workers)
        ]
        counts = await asyncio.gather(*clients)
        results[kind] = sum(counts) / (time.perf_counter() - started)
        results[f"{kind}_cpu"] = cpu.shares()
    return results


def load_main(args: argparse.Namespace) -> None:
    """The load process: reads the setup, runs one phase, prints its figures as JSON."""
    setup = json.loads(Path(args.setup).read_text())
    try:
        from uvloop import run
    except ImportError:
        run = asyncio.run
    phase = run_fleet if args.phase == "fleet" else run_saturation
    figures = json.dumps(run(phase(args.port, setup, args)))
    os.set_blocking(sys.stdout.fileno(), True)  # the loop may leave it non-blocking: a long
    print(figures)  # line to a full pipe was cut at 64 KiB
