"""The experiment's PNGs: success per behaviour, wall distance over time with the setpoint's
band, and the reasoning cycle's stage times (as the paper's Figs. 6 and 7)."""

from __future__ import annotations

from pathlib import Path

from robot_client.experiment.criteria import WALL_BAND_M
from robot_client.experiment.report import STAGES, stage_times_us
from robot_client.experiment.trials import TrialResult


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_all(report: dict, results: dict[str, list[TrialResult]], setpoint_m: float,
             out: Path, title: str) -> list[Path]:
    """Draws the three PNGs into `out` and returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "success.png", out / "wall_distance.png", out / "reasoning.png"]
    success(report, paths[0], title)
    wall_distance(results, setpoint_m, paths[1], title)
    stage_times(results, paths[2], title)
    return paths


def success(report: dict, path: Path, title: str) -> None:
    """A bar per behaviour: its success rate, labelled k/n."""
    plt = _pyplot()
    names = list(report["behaviours"])
    entries = [report["behaviours"][n] for n in names]
    rates = [e["successes"] / e["trials"] if e["trials"] else 0.0 for e in entries]
    fig, ax = plt.subplots(figsize=(9, 4))
    bars = ax.bar(range(len(names)), [100 * r for r in rates], color="#3b6ea5")
    for bar, e in zip(bars, entries, strict=True):
        label = f"{e['successes']}/{e['trials']}" if e["trials"] else "no spot"
        ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height() + 1, label, ha="center")
    ax.set_xticks(range(len(names)), [n.replace("_", "\n", 1) for n in names], fontsize=8)
    ax.set_ylim(0, 112)
    ax.set_ylabel("success [%]")
    ax.set_title(f"Success per behaviour: {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def wall_distance(results: dict[str, list[TrialResult]], setpoint_m: float, path: Path,
                  title: str) -> None:
    """Every wall-following trial's true wall distance over time, the setpoint and its band."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for r in results.get("wall_following", []):
        if r.wall:
            t0 = r.wall[0][0]
            ax.plot([t - t0 for t, _ in r.wall], [d for _, d in r.wall], lw=0.6, alpha=0.6)
    ax.axhline(setpoint_m, color="black", lw=1, label=f"setpoint {setpoint_m} m")
    ax.axhspan(setpoint_m - WALL_BAND_M, setpoint_m + WALL_BAND_M, color="#9ecae1", alpha=0.35,
               label=f"band +-{WALL_BAND_M} m")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance to the right-hand wall [m]")
    ax.set_ylim(setpoint_m - 3 * WALL_BAND_M, setpoint_m + 3 * WALL_BAND_M)
    ax.legend(loc="upper right")
    ax.set_title(f"Wall following, true distance: {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def stage_times(results: dict[str, list[TrialResult]], path: Path, title: str) -> None:
    """Box plots of each stage's time and the whole cycle's, log scale, means marked."""
    plt = _pyplot()
    times = stage_times_us(results)
    fig, ax = plt.subplots(figsize=(8, 4))
    if len(times):
        columns = [times[:, k] for k in range(len(STAGES))] + [times.sum(axis=1)]
        columns = [c.clip(min=0.01) for c in columns]
        ax.boxplot(columns, showmeans=True, whis=(1, 99), flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(columns) + 1), [*STAGES, "total"])
        ax.set_yscale("log")
        for k, c in enumerate(columns, 1):
            ax.annotate(f"mean {c.mean():.1f}", (k, c.max()), ha="center", fontsize=8,
                        xytext=(0, 4), textcoords="offset points")
    ax.axhline(100_000, color="#c0392b", lw=1, ls="--", label="0.1 s period")
    ax.set_ylabel("time per reasoning cycle [us]")
    ax.legend(loc="lower right")
    ax.set_title(f"Reasoning cycle per stage ({len(times)} cycles): {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
