"""The whole experiment: every behaviour's trials at the map's spots, with progress, the
summary, the JSON and the plots (`hermes experiment`)."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from agent.ast import Program
from robot_client.config import ConfigError, RobotConfig, load_config
from robot_client.experiment.behaviours import BEHAVIOURS
from robot_client.experiment.report import missing_reason, summary, table
from robot_client.experiment.spots import find_spots
from robot_client.experiment.trials import TrialResult, WorldCache, run_trial
from sim.map_model import MapError, TunnelMap
from sim.tunnel_map import load_map, map_path

PROGRESS_EVERY = 10  # trials between progress lines within a behaviour


def run_experiment(m: TunnelMap, trials: int, seed: int, config: RobotConfig,
                   behaviours: Iterable[str] = BEHAVIOURS, program: Program | None = None,
                   say: Callable[[str], None] = lambda text: None) -> dict[str, list[TrialResult]]:
    """Runs `trials` trials of each behaviour, the spots taken in turn; a behaviour the map
    has no spot for gets none (and says why)."""
    spots = find_spots(m, config.beliefs["wallFollowDistanceSetpoint"])
    worlds, results = WorldCache(), {}
    for name in behaviours:
        here = spots[name]
        if not here:
            say(f"{name}: skipped, {missing_reason(name)}")
            results[name] = []
            continue
        say(f"{name}: {trials} trials at {len(here)} spot{'s' * (len(here) > 1)}")
        started, runs = time.monotonic(), []
        for index in range(trials):
            runs.append(run_trial(here[index % len(here)], index, seed, config, worlds, program))
            if (index + 1) % PROGRESS_EVERY == 0 and index + 1 < trials:
                say(f"  {index + 1}/{trials}: {sum(r.ok for r in runs)} succeeded")
        results[name] = runs
        say(f"  {sum(r.ok for r in runs)}/{trials} succeeded "
            f"({time.monotonic() - started:.1f} s)")
    return results


def experiment_command(args) -> int:
    """`hermes experiment`: runs, prints the table, writes --json and the --out plots."""
    try:
        m = load_map(map_path(args.map))
        config = load_config(args.config) if args.config else load_config()
    except (MapError, ConfigError) as exc:
        print(f"hermes experiment: error: {exc}", file=sys.stderr)
        return 1
    say = lambda text: print(text, flush=True)  # noqa: E731
    say(f"experiment on {m.name}: {args.trials} trials per behaviour, seed {args.seed}")
    started = time.monotonic()
    behaviours = args.behaviour or BEHAVIOURS
    results = run_experiment(m, args.trials, args.seed, config, behaviours, say=say)
    setpoint = config.beliefs["wallFollowDistanceSetpoint"]
    report = summary(results, setpoint)
    say("")
    say(table(report))
    say(f"run time {time.monotonic() - started:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
        say(f"figures written to {args.json}")
    if args.out:
        from robot_client.experiment.plots import draw_all

        title = f"{m.name}, {args.trials} trials, seed {args.seed}"
        for path in draw_all(report, results, setpoint, Path(args.out), title):
            say(f"plot: {path}")
    return 0
