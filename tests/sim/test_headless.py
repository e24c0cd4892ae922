"""Headless runs report progress on long runs and summarise what happened."""

from __future__ import annotations

from itertools import count

from sim.headless import run_headless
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
    assert report.sim_s == 6.0 and report.robots == 2
    assert "2 robots" in report.summary()
