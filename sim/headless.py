"""A headless fleet run with the scripted wall follower, and its summary."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.controllers import WallFollower
from sim.map_model import TunnelMap
from sim.simulator import SimConfig, Simulator
from sim.spawn import spawn_poses
from sim.world import build_world

PROGRESS_EVERY_S = 2.0  # [s] of wall time between progress lines


@dataclass(frozen=True)
class RunReport:
    """What a headless run did."""

    map_name: str
    robots: int
    seed: int
    sim_s: float
    wall_s: float
    distance_m: np.ndarray  # per robot
    collisions: np.ndarray  # per robot
    tracks: np.ndarray  # (T, N, 2) positions at the start and after every simulated second

    def summary(self) -> str:
        """A few lines for people: distance, collisions, speed against real time."""
        bumped = np.flatnonzero(self.collisions)
        who = ", ".join(str(i) for i in bumped[:10]) + (" ..." if len(bumped) > 10 else "")
        lines = [
            f"map {self.map_name}: {self.robots} robots, seed {self.seed}",
            f"distance driven: {self.distance_m.sum():.1f} m in all, "
            f"{self.distance_m.mean():.1f} m per robot on average",
            f"collisions: {int(self.collisions.sum())}"
            + (f" (robots {who})" if len(bumped) else ""),
            f"simulated {self.sim_s:.1f} s in {self.wall_s:.2f} s of wall time: "
            f"{self.sim_s / max(self.wall_s, 1e-9):.1f}x real time",
        ]
        return "\n".join(lines)


def run_headless(m: TunnelMap, robots: int, seconds: float, seed: int, realtime: bool = False,
                 backend: str = "numba",
                 progress: Callable[[float, float, float], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> RunReport:
    """Runs `robots` wall followers for `seconds` of sim time; reports progress every 2 s."""
    world = build_world(m)
    sim = Simulator(world, spawn_poses(m, robots), seed, SimConfig(backend=backend))
    controller = WallFollower(sim)
    tracks = [sim.poses[:, :2].copy()]
    started = last_report = clock()
    while sim.now_s < seconds - 1e-9:
        sim.run(min(1.0, seconds - sim.now_s), controller, realtime=realtime, clock=clock)
        tracks.append(sim.poses[:, :2].copy())
        if progress is not None and clock() - last_report >= PROGRESS_EVERY_S:
            progress(sim.now_s, seconds, clock() - started)
            last_report = clock()
    return RunReport(m.name, robots, seed, sim.now_s, clock() - started,
                     sim.distance_m.copy(), sim.collisions.copy(), np.array(tracks))
