"""Headless runs report progress on long runs and summarise what the simulation measured."""

from __future__ import annotations

from itertools import count

import numpy as np

from sim.headless import RunReport, run_headless
from sim.tunnel_map import load_map, shipped_map_path


def test_long_runs_report_progress():
    ticks = count()
    wall = lambda: float(next(ticks))  # noqa: E731 - a clock that moves 1 s per reading
    seen = []
    report = run_headless(load_map(shipped_map_path("test-maze")), robots=2, seconds=6.0, seed=0,
                          progress=lambda *a: seen.append(a), clock=wall)
    assert len(seen) >= 2
    sim_s = [s for s, _, _ in seen]
    assert sim_s == sorted(sim_s) and all(total == 6.0 for _, total, _ in seen)
    # what the run measured: each robot drove, and at least the straight hops between the
    # positions sampled every simulated second
    assert report.tracks.shape == (7, 2, 2)  # the start, then after each of the 6 seconds
    hops = np.linalg.norm(np.diff(report.tracks, axis=0), axis=2).sum(axis=0)
    assert np.all(hops > 0.5) and np.all(report.distance_m >= hops - 1e-9)
    assert f"distance driven: {report.distance_m.sum():.1f} m in all" in report.summary()


def test_summary_counts_collisions_and_names_the_robots():
    report = RunReport("test-maze", robots=3, seed=0, sim_s=10.0, wall_s=2.0,
                       distance_m=np.array([1.0, 2.0, 3.5]), collisions=np.array([0, 2, 1]),
                       tracks=np.zeros((11, 3, 2)))
    lines = report.summary().splitlines()
    assert lines[1] == "distance driven: 6.5 m in all, 2.2 m per robot on average"
    assert lines[2] == "collisions: 3 (robots 1, 2)"
    assert lines[3].endswith("5.0x real time")
