"""Simulator benchmark: LiDAR scans per second, and whole steps for fleets of 1 to 1,000.

Run: .venv/bin/python bench/bench_sim.py [--quick]
Prints the figures; targets (one core): 100 robots >= 10x real time, 1,000 robots >= 1x.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from sim.controllers import WallFollower  # noqa: E402
from sim.raycast import cast_scans, circles_with_robots  # noqa: E402
from sim.raycast_numpy import cast_scans_numpy  # noqa: E402
from sim.sensors import SensorConfig, beam_angles_rad  # noqa: E402
from sim.simulator import Simulator  # noqa: E402
from sim.spawn import spawn_poses  # noqa: E402
from sim.tunnel_map import load_map, shipped_map_path  # noqa: E402
from sim.world import build_world  # noqa: E402


def scans_per_second(cast, poses: np.ndarray, min_s: float = 1.0) -> float:
    """How many 360-beam scans per second `cast(poses)` manages, repeating for `min_s`."""
    cast(poses[:2])  # compile / warm up
    done, started = 0, time.perf_counter()
    while time.perf_counter() - started < min_s:
        cast(poses)
        done += len(poses)
    return done / (time.perf_counter() - started)


def bench_lidar(world, quick: bool) -> list[tuple[str, float]]:
    """Scans per second for the numba grid walk, the NumPy fallback and naive NumPy."""
    angles, config = beam_angles_rad(SensorConfig()), SensorConfig()
    poses = spawn_poses(world.map, 1000)
    few = poses[:: 10 if quick else 5]

    def numba(p):
        return cast_scans(world, p, angles, config.lidar_max_m, 0.164)

    def fallback(p):
        return cast_scans(world, p, angles, config.lidar_max_m, 0.164, backend="numpy")

    def naive(p):
        circles = circles_with_robots(world, p, 0.164)
        return cast_scans_numpy(world, p, angles, config.lidar_max_m, circles,
                                np.arange(len(p)), naive=True)

    return [("numba grid walk (batch of 1000)", scans_per_second(numba, poses)),
            ("NumPy fallback (segments near the robot)", scans_per_second(fallback, few)),
            ("naive NumPy (every segment)", scans_per_second(naive, few))]


def bench_fleet(world, robots: int, sim_s: float) -> tuple[float, float]:
    """(real-time factor, ms per step) of wall followers with every sensor on."""
    sim = Simulator(world, spawn_poses(world.map, robots), seed=1)
    controller = WallFollower(sim)
    sim.run(0.5, controller)  # warm up
    started = time.perf_counter()
    sim.run(sim_s, controller)
    wall_s = time.perf_counter() - started
    steps = round(sim_s / sim.config.dt_s)
    return sim_s / wall_s, 1000.0 * wall_s / steps


def main(argv: list[str] | None = None) -> int:
    """Runs the benchmark and prints its tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args(argv)
    world = build_world(load_map(shipped_map_path("carleton")))
    print(f"campus map: {len(world.segments)} segments, grid {world.grid.nx}x{world.grid.ny} "
          f"cells of {world.grid.cell_m} m; one core (NUMBA_NUM_THREADS=1)")
    print("\nLiDAR ray casting (360 beams, 12 m)")
    print(f"  {'method':44} {'scans/s':>10}")
    for name, rate in bench_lidar(world, args.quick):
        print(f"  {name:44} {rate:10,.0f}")
    print("\nWhole simulation steps (50 Hz: motion, collisions, LiDAR 10 Hz, beacons 3 Hz, IR,")
    print("bumper; right-wall-following controller at 10 Hz)")
    print(f"  {'robots':>6} {'sim s':>6} {'ms/step':>9} {'x real time':>12}  target")
    for robots, target in ((1, None), (10, None), (100, 10.0), (1000, 1.0)):
        sim_s = (5.0 if robots >= 1000 else 10.0) * (0.5 if args.quick else 1.0)
        rtf, ms = bench_fleet(world, robots, sim_s)
        met = "" if target is None else ("met" if rtf >= target else "MISSED")
        verdict = "" if target is None else f">= {target:g}x  {met}"
        print(f"  {robots:6d} {sim_s:6.1f} {ms:9.2f} {rtf:12.1f}  {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
