"""The experiment's figures: per behaviour the success rate, the wall distance against the
setpoint, the reasoning cycle's stage times (as the paper's Fig. 6); as JSON and as a table."""

from __future__ import annotations

import numpy as np

from robot_client.experiment.behaviours import BEHAVIOURS, MANOEUVRES
from robot_client.experiment.criteria import WALL_BAND_M
from robot_client.experiment.trials import TrialResult

STAGES = ("sense", "deliberate", "act")
MISSING = {
    "wall_following": "no straight hallway of 4 m or more clear of obstacles",
    "docking": "no dock with room to drive up to it",
    "collision": "no hallway long enough to place an obstacle in",
}


def missing_reason(behaviour: str) -> str:
    """Why a map has no spot for a behaviour."""
    if behaviour in MANOEUVRES:
        return (f"no intersection where {MANOEUVRES[behaviour]} leads into a tunnel, with room to "
                "drive up to it and out of it")
    return MISSING[behaviour]


def summary(results: dict[str, list[TrialResult]], setpoint_m: float) -> dict:
    """The JSON object: `behaviours` (those run, an empty list of trials where the map had no
    spot), `wall_distance_m`, `reasoning_us`."""
    behaviours = {}
    for name in [b for b in BEHAVIOURS if b in results]:
        runs = results[name]
        entry = {"trials": len(runs), "successes": sum(r.ok for r in runs)}
        if not runs:
            entry["missing"] = missing_reason(name)
        else:
            entry["rate"] = round(entry["successes"] / len(runs), 4)
            entry["spots"] = len({r.spot.label for r in runs})
            entry["collisions"] = sum(r.collisions for r in runs)
            entry["mean_trial_s"] = round(float(np.mean([r.seconds for r in runs])), 2)
            entry["failures"] = [{"trial": r.index, "spot": r.spot.label, "why": r.why}
                                 for r in runs if not r.ok]
        behaviours[name] = entry
    if results.get("wall_following"):
        behaviours["wall_following"].update(setpoint_m=setpoint_m, band_m=WALL_BAND_M)
    return {"behaviours": behaviours, "wall_distance_m": wall_distance(results),
            "reasoning_us": reasoning(results)}


def wall_distance(results: dict[str, list[TrialResult]]) -> dict:
    """Mean and standard deviation of the true wall distance over every wall-following period."""
    values = [d for r in results.get("wall_following", []) for _, d in r.wall]
    if not values:
        return {"mean": None, "std": None}
    return {"mean": round(float(np.mean(values)), 4), "std": round(float(np.std(values)), 4)}


def stage_times_us(results: dict[str, list[TrialResult]]) -> np.ndarray:
    """Every reasoning cycle's (sense, deliberate, act) times, in microseconds."""
    rows = [r.stages_ns for runs in results.values() for r in runs]
    if not rows:
        return np.zeros((0, 3))
    return np.concatenate(rows).astype(np.float64) / 1000.0


def reasoning(results: dict[str, list[TrialResult]]) -> dict:
    """Per stage and in total: mean, std, median, p99 and max of the cycle times (us)."""
    times = stage_times_us(results)
    out: dict = {"cycles": int(len(times))}
    if not len(times):
        return out
    columns = {name: times[:, k] for k, name in enumerate(STAGES)}
    columns["total"] = times.sum(axis=1)
    for name, v in columns.items():
        out[name] = {"mean": round(float(v.mean()), 2), "std": round(float(v.std()), 2),
                     "p50": round(float(np.percentile(v, 50)), 2),
                     "p99": round(float(np.percentile(v, 99)), 2),
                     "max": round(float(v.max()), 2)}
    return out


def table(report: dict) -> str:
    """The summary as text: one line per behaviour, then the wall distance and stage times."""
    lines = [f"{'behaviour':<22} {'success':>9} {'rate':>7}  spots  notes"]
    for name, b in report["behaviours"].items():
        if not b["trials"]:
            lines.append(f"{name:<22} {'-':>9} {'-':>7}      -  {b['missing']}")
            continue
        note = "; ".join(f"#{f['trial']} {f['spot']}: {f['why']}" for f in b["failures"][:2])
        more = len(b["failures"]) - 2
        note += f"; and {more} more" if more > 0 else ""
        lines.append(f"{name:<22} {b['successes']:>4}/{b['trials']:<4} {b['rate']:>7.1%}  "
                     f"{b['spots']:>5}  {note}")
    wall = report["wall_distance_m"]
    if wall["mean"] is not None:
        wf = report["behaviours"]["wall_following"]
        lines.append(f"wall distance: mean {wall['mean']:.3f} m, std {wall['std']:.3f} m "
                     f"(setpoint {wf['setpoint_m']} m, band +-{wf['band_m']} m)")
    r = report["reasoning_us"]
    if r["cycles"]:
        lines.append(f"reasoning cycle ({r['cycles']} cycles, us): " + ", ".join(
            f"{s} {r[s]['mean']:.1f} +- {r[s]['std']:.1f} (p99 {r[s]['p99']:.0f}, max "
            f"{r[s]['max']:.0f})" for s in (*STAGES, "total")))
    return "\n".join(lines)
