"""`hermes sim --server URL --key KEY ...`: a simulated fleet delivering for a running server.

Called from `hermes sim` (sim/cli.py) when `--server` is given; the simulator itself knows
nothing of agents or HTTP.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import httpx

from robot_client.config import ConfigError, load_config
from robot_client.fleet import Fleet, build_robots, place_at_docks
from robot_client.registry import RegistryError, destinations, register
from server.protocol import API_PREFIX
from sim.map_model import TunnelMap
from sim.simulator import SimConfig, Simulator
from sim.world import build_world

PROGRESS_EVERY_S = 2.0  # [s] of wall time between progress lines
FLEET_SIM = SimConfig()  # the simulator's 50 Hz steps: coarser ones miss bumps


def run_fleet(args, m: TunnelMap) -> int:
    """Runs the fleet against the server until `--seconds` of simulated time, or Ctrl-C."""
    try:
        config = load_config(args.config) if args.config else load_config()
        return asyncio.run(_run(args, m, config))
    except (RegistryError, ConfigError) as exc:
        print(f"hermes sim: error: {exc}", file=sys.stderr)
        return 1
    except httpx.HTTPError as exc:
        print(f"hermes sim: error: cannot reach {args.server}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
        return 130


async def _run(args, m: TunnelMap, config, stop: threading.Event | None = None) -> int:
    async with httpx.AsyncClient(base_url=args.server, timeout=10.0) as client:
        homes = await _homes(client, args.key, m, args.robots)
        names = [f"{args.name_prefix}-{i + 1}" for i in range(args.robots)]
        tokens = Path(args.tokens) if args.tokens else None
        registered = await register(client, args.key, names, homes, tokens)
        sim = Simulator(build_world(m), [], args.seed, FLEET_SIM)
        place_at_docks(sim, [r.home for r in registered])
        fleet = Fleet(sim, build_robots(sim, client, registered, config, args.seed))
        await fleet.announce()
        print(f"{len(registered)} robots at their docks: "
              + ", ".join(f"{r.name} (id {r.id}) at {r.home}" for r in registered))
        progress = Progress(client, args.key)
        seconds = args.seconds if args.seconds is not None else math.inf
        until = progress.all_delivered if args.until_delivered else None
        if stop is not None:
            until = _stopped(stop)
        on_check = progress.report if getattr(args, "progress", True) else None
        try:
            await fleet.run(seconds, lockstep=False, speed=args.speed or 1.0, until=until,
                            on_check=on_check, check_every_s=1.0)
        finally:
            await fleet.close()
        await progress.report(fleet, force=True)
    return 0


def _stopped(stop: threading.Event):
    """An `until` for the fleet that holds once `stop` is set."""

    async def stopped() -> bool:
        return stop.is_set()

    return stopped


@dataclass
class FleetHandle:
    """A fleet running in a thread of its own; `.stop()` ends it after its calls under way."""

    thread: threading.Thread
    stopping: threading.Event

    def stop(self, timeout_s: float = 15.0) -> None:
        """Stops the fleet at its next check (a simulated second) and waits for it."""
        self.stopping.set()
        self.thread.join(timeout=timeout_s)


def start_fleet(server_url: str, key: str, m: TunnelMap, *, robots: int, seed: int,
                speed: float = 1.0, name_prefix: str = "hermes") -> FleetHandle:
    """Starts `robots` simulated robots delivering for the server at `server_url` (admin key
    `key`), paced at `speed` times the wall clock, in a background thread; for `hermes demo`."""
    args = argparse.Namespace(server=server_url, key=key, robots=robots, seed=seed, speed=speed,
                              name_prefix=name_prefix, tokens=None, seconds=None,
                              until_delivered=False, progress=False)
    stopping = threading.Event()

    def run() -> None:
        try:
            asyncio.run(_run(args, m, load_config(), stopping))
        except (RegistryError, httpx.HTTPError) as exc:
            print(f"  fleet stopped: {exc}", file=sys.stderr, flush=True)

    thread = threading.Thread(target=run, name="hermes-fleet", daemon=True)
    thread.start()
    return FleetHandle(thread, stopping)


async def _homes(client: httpx.AsyncClient, key: str, m: TunnelMap, count: int) -> list[str]:
    """One dock per robot, from the server's map, which must be the simulated one."""
    docks = await destinations(client, key)
    simulated = {node.name for node in m.nodes if node.kind == "destination"}
    if set(docks) != simulated:
        raise RegistryError(f"the server's map has docks {sorted(docks)}, the simulated map "
                            f"{sorted(simulated)}: run both on the same map file")
    if count > len(docks):
        raise RegistryError(f"{count} robots but only {len(docks)} docks to keep them at")
    return docks[:count]


class Progress:
    """Prints deliveries done and each robot's state every couple of wall seconds."""

    def __init__(self, client: httpx.AsyncClient, key: str) -> None:
        self.client, self.key = client, key
        self.next_wall_s = time.monotonic()

    async def report(self, fleet: Fleet, force: bool = False) -> None:
        """One progress line (at most every PROGRESS_EVERY_S of wall time unless forced)."""
        if not force and time.monotonic() < self.next_wall_s:
            return
        self.next_wall_s = time.monotonic() + PROGRESS_EVERY_S
        robots = " ".join(f"{r.name}:{r.layer()}@{r.reported or '?'}"
                          + ("" if r.link.reachable else "(server unreachable)")
                          for r in fleet.robots)
        print(f"t={fleet.sim.now_s:8.1f} s  {await self._deliveries()}  {robots}", flush=True)

    async def _rows(self) -> list[dict] | None:
        try:
            response = await self.client.get(f"{API_PREFIX}/deliveries",
                                             headers={"Authorization": f"Bearer {self.key}"})
            response.raise_for_status()
        except httpx.HTTPError:
            return None
        return response.json()

    async def _deliveries(self) -> str:
        rows = await self._rows()
        if rows is None:
            return "deliveries: unknown (server unreachable)"
        done = sum(d["status"] == "delivered" for d in rows)
        return f"deliveries: {done}/{len(rows)} delivered"

    async def all_delivered(self) -> bool:
        """Whether the server has deliveries and every one is delivered."""
        rows = await self._rows()
        return bool(rows) and all(d["status"] == "delivered" for d in rows)
